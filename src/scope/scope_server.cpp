#include "ctracc/scope/scope_server.hpp"

#include <fmt/format.h>
#include <httplib.h>

#include <chrono>
#include <cmath>
#include <fstream>
#include <sstream>

#include "ctracc/app/control_client.hpp"
#include "scope_page.hpp"

namespace ctracc::scope {
namespace {

using Clock = std::chrono::steady_clock;

double now_s() {
  return std::chrono::duration<double>(Clock::now().time_since_epoch()).count();
}

std::string read_file(const std::string& path, const char* what) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream bytes;
  if (!in || !(bytes << in.rdbuf()))
    throw ScopeError(fmt::format("{}: cannot read {}", what, path));
  return bytes.str();
}

void check_range(const char* name, double value, double low, double high) {
  if (!(value >= low && value <= high))
    throw ScopeError(fmt::format("{}: {} is out of range [{}, {}]", name, value, low, high));
}

}  // namespace

ScopeServer::ScopeServer(Options options) : options_(std::move(options)) {
  if (options_.socket_path.empty()) throw ScopeError("--socket: the control socket path is empty");
  check_range("--poll-interval", options_.poll_interval_s, 0.01, 10.0);
  check_range("--window", options_.window_s, 0.1, 3600.0);
  check_range("--request-timeout", options_.request_timeout_s, 0.01, 60.0);
  if (options_.port < 0 || options_.port > 65535)
    throw ScopeError(fmt::format("--listen: port {} is out of range [0, 65535]", options_.port));
  if (options_.max_event_clients < 1 || options_.max_event_clients > 64)
    throw ScopeError("--max-event-clients: must be in [1, 64]");
  chartjs_ = read_file(options_.chartjs_path, "--chartjs");
  http_ = std::make_unique<httplib::Server>();
  // One thread per open event stream, and four more for the page and /metrics.
  const std::size_t threads = options_.max_event_clients + 4;
  http_->new_task_queue = [threads] { return new httplib::ThreadPool(threads); };
  http_->set_read_timeout(5, 0);
  http_->set_write_timeout(5, 0);
  setup_routes();
  port_ = options_.port == 0
              ? http_->bind_to_any_port(options_.host)
              : (http_->bind_to_port(options_.host, options_.port) ? options_.port : -1);
  if (port_ <= 0) {
    throw ScopeError(
        fmt::format("--listen: cannot listen on {}:{} (in use, or not an address "
                    "of this machine)",
                    options_.host, options_.port));
  }
}

ScopeServer::~ScopeServer() {
  stop();
}

void ScopeServer::run() {
  poller_ = std::thread([this] { poll_loop(); });
  http_->listen_after_bind();
  stop();
  if (poller_.joinable()) poller_.join();
}

void ScopeServer::stop() {
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  changed_.notify_all();
  if (http_) http_->stop();
}

void ScopeServer::poll_loop() {
  std::unique_ptr<app::ControlClient> client;
  auto next = Clock::now();
  const auto interval = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(options_.poll_interval_s));
  std::unique_lock<std::mutex> lock(mutex_);
  while (!stopping_) {
    lock.unlock();
    nlohmann::json reply;
    std::string error;
    try {
      if (!client) {
        app::ControlClientOptions o;
        o.socket_path = options_.socket_path;
        o.timeout_s = options_.request_timeout_s;
        o.max_reply_bytes = std::size_t{1} << 20;
        client = std::make_unique<app::ControlClient>(o);
      }
      reply = client->request({{"cmd", "metrics"}});
      if (!reply.value("ok", false)) error = reply.value("error", std::string("refused"));
    } catch (const std::exception& e) {
      error = e.what();
      client.reset();  // connect again next time
    }
    lock.lock();
    ++sample_.polls;
    if (error.empty()) {
      take(std::move(reply));
    } else {
      ++poll_failures_;
      sample_.metrics = nullptr;
      sample_.error = error;
    }
    changed_.notify_all();
    next += interval;
    if (next < Clock::now()) next = Clock::now();  // after a slow reply: no burst to catch up
    changed_.wait_until(lock, next, [this] { return stopping_; });
  }
}

// Called with mutex_ held.
void ScopeServer::take(nlohmann::json reply) {
  const double t = now_s();
  try {
    const nlohmann::json& q = reply.at("q");
    const nlohmann::json& qd = reply.at("qd");
    ErrorSample s{t, {}};
    for (std::size_t j = 0; j < q.size() && j < qd.size(); ++j) {
      const double e = qd.at(j).get<double>() - q.at(j).get<double>();
      s.squared.push_back(e * e);
    }
    window_.push_back(std::move(s));
  } catch (const nlohmann::json::exception&) {
    // q or qd null (not finite): no sample for the RMS this time.
  }
  while (!window_.empty() && window_.front().time_s < t - options_.window_s) window_.pop_front();
  ++sample_.sequence;
  sample_.metrics = std::move(reply);
  sample_.error.clear();
}

std::string ScopeServer::metrics_text() const {
  const std::lock_guard<std::mutex> lock(mutex_);
  ScopeFigures f;
  f.window_s = options_.window_s;
  f.poll_failures = poll_failures_;
  f.samples = window_.size();
  if (!window_.empty()) {
    f.tracking_error_rms_rad.assign(window_.front().squared.size(), 0.0);
    for (const ErrorSample& s : window_) {
      for (std::size_t j = 0; j < f.tracking_error_rms_rad.size() && j < s.squared.size(); ++j)
        f.tracking_error_rms_rad[j] += s.squared[j];
    }
    for (double& v : f.tracking_error_rms_rad)
      v = std::sqrt(v / static_cast<double>(window_.size()));
  }
  const bool up = sample_.metrics.is_object();
  return prometheus_text(up ? &sample_.metrics : nullptr, f);
}

nlohmann::json ScopeServer::event_json(const ScopeSample& sample) {
  if (!sample.metrics.is_object())
    return {{"sequence", sample.sequence},
            {"error", sample.error.empty() ? "no reply yet" : sample.error}};
  const nlohmann::json& m = sample.metrics;
  return {{"sequence", sample.sequence},
          {"state", m.at("state")},
          {"fault", m.at("fault")},
          {"joints", m.at("joints")},
          {"loop_time_s", m.at("loop_time_s")},
          {"q", m.at("q")},
          {"qd", m.at("qd")},
          {"dq", m.at("dq")},
          {"tau", m.at("tau")},
          {"effort_limit_Nm", m.at("limits").at("effort_limit_Nm")},
          {"wake_p99_ns", m.at("latency").at("wake_ns").at("p99")},
          {"overruns", m.at("overruns")},
          {"wake_histogram", m.at("histograms").at("wake")}};
}

void ScopeServer::setup_routes() {
  http_->Get("/", [](const httplib::Request&, httplib::Response& res) {
    res.set_content(scope_page_html(), "text/html; charset=utf-8");
  });
  http_->Get("/chart.js", [this](const httplib::Request&, httplib::Response& res) {
    res.set_content(chartjs_, "text/javascript; charset=utf-8");
  });
  http_->Get("/metrics", [this](const httplib::Request&, httplib::Response& res) {
    try {
      res.set_content(metrics_text(), "text/plain; version=0.0.4; charset=utf-8");
    } catch (const std::exception& e) {
      res.status = 500;
      res.set_content(fmt::format("ctracc-scope: the daemon's reply lacks a field: {}\n", e.what()),
                      "text/plain; charset=utf-8");
    }
  });
  http_->Get("/events", [this](const httplib::Request&, httplib::Response& res) {
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      if (event_clients_ >= options_.max_event_clients) {
        res.status = 503;
        res.set_content(fmt::format("ctracc-scope: {} event streams are open, the most it serves\n",
                                    options_.max_event_clients),
                        "text/plain; charset=utf-8");
        return;
      }
      ++event_clients_;
    }
    res.set_header("Cache-Control", "no-cache");
    auto last = std::make_shared<std::uint64_t>(0);
    res.set_chunked_content_provider(
        "text/event-stream",
        [this, last](std::size_t, httplib::DataSink& sink) {
          std::string chunk;
          {
            std::unique_lock<std::mutex> lock(mutex_);
            changed_.wait_for(lock, std::chrono::seconds(1),
                              [&] { return stopping_ || sample_.polls != *last; });
            if (stopping_) {
              sink.done();
              return true;
            }
            if (sample_.polls != *last) {
              *last = sample_.polls;
              try {
                chunk = "event: sample\ndata: " + event_json(sample_).dump() + "\n\n";
              } catch (const std::exception& e) {
                chunk =
                    "event: sample\ndata: " + nlohmann::json{{"error", e.what()}}.dump() + "\n\n";
              }
            } else {
              chunk = ": idle\n\n";  // a comment: finds a closed client within a second
            }
          }
          return sink.write(chunk.data(), chunk.size());
        },
        [this](bool) {
          const std::lock_guard<std::mutex> lock(mutex_);
          --event_clients_;
        });
  });
}

}  // namespace ctracc::scope
