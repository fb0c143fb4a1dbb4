#include "ctracc/app/theta_store.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <utility>

#include "ctracc/common/atomic_file_write.hpp"
#include "ctracc/common/errno_text.hpp"
#include "ctracc/telemetry/regular_file.hpp"

namespace ctracc::app {
namespace {

constexpr const char* kFormat = "ctracc-theta";
constexpr int kVersion = 1;
// Far above any rule base layout (5^6 rules of ~25 characters is 0.4 MB); bounds what a corrupt
// or hostile file can make the daemon read into memory.
constexpr std::size_t kMaxThetaFileBytes = std::size_t{64} << 20;

std::string number_text(double v) {
  return fmt::format("{}", v);
}

// A JSON value as it stands in the file, for a message: at most 40 characters, never throwing
// (invalid UTF-8 is replaced).
std::string json_text(const nlohmann::json& value) {
  std::string text = value.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  if (text.size() > 40) text = text.substr(0, 37) + "...";
  return text;
}

}  // namespace

ThetaStore::ThetaStore(Options options) : options_(std::move(options)) {}

std::string ThetaStore::path() const {
  return (std::filesystem::path(options_.directory) / options_.file_name).string();
}

void ThetaStore::save(const std::string& fingerprint,
                      const std::vector<Eigen::VectorXd>& theta) const {
  const std::string target = path();
  nlohmann::json bases = nlohmann::json::array();
  for (std::size_t b = 0; b < theta.size(); ++b) {
    nlohmann::json values = nlohmann::json::array();
    for (Eigen::Index l = 0; l < theta[b].size(); ++l) {
      if (!std::isfinite(theta[b][l])) {
        throw ThetaStoreError(fmt::format("{}: not saved: rule base {} value {} is {}", target, b,
                                          l, number_text(theta[b][l])));
      }
      values.push_back(theta[b][l]);
    }
    bases.push_back({{"rules", theta[b].size()}, {"theta", std::move(values)}});
  }
  const auto now = std::chrono::system_clock::now().time_since_epoch();
  const nlohmann::json document = {
      {"format", kFormat},
      {"version", kVersion},
      {"fingerprint", fingerprint},
      {"saved_unix_s", std::chrono::duration_cast<std::chrono::seconds>(now).count()},
      {"rule_bases", std::move(bases)}};
  const std::string text = document.dump(1) + "\n";

  if (options_.create_directory) {
    const std::string& dir = options_.directory;
    if (::mkdir(dir.c_str(), 0750) != 0 && errno != EEXIST) {
      throw ThetaStoreError(
          fmt::format("{}: cannot create the state directory: {}", dir, common::errno_text(errno)));
    }
  }
  try {
    common::write_file_atomically(target, text, 0640);
  } catch (const common::AtomicFileWriteError& e) {
    throw ThetaStoreError(e.what());
  }
}

ThetaLoadResult ThetaStore::load(const std::string& fingerprint,
                                 const std::vector<std::size_t>& sizes) const {
  const std::string file = path();
  ThetaLoadResult result;
  // Every refusal is "FILE: reason" or "FILE: field.path: reason" (the form of config errors).
  auto refuse = [&](const std::string& field, const std::string& reason) {
    result.reason = field.empty() ? fmt::format("{}: {}", file, reason)
                                  : fmt::format("{}: {}: {}", file, field, reason);
    return result;
  };
  // Never blocks (a FIFO at the path), never follows a planted symbolic link.
  const telemetry::SafeOpenResult opened = telemetry::open_file_safely(file, O_RDONLY, 0, true);
  if (!opened.ok()) {
    if (opened.refusal.empty() && opened.error_number == ENOENT) {
      return refuse("", "does not exist (no saved Theta)");
    }
    result.reason = opened.message(file, "cannot read");
    return result;
  }
  struct stat st {};
  if (::fstat(opened.fd, &st) == 0 && st.st_size > static_cast<off_t>(kMaxThetaFileBytes)) {
    ::close(opened.fd);
    return refuse("", fmt::format("{} bytes, more than a Theta file can be ({} bytes)", st.st_size,
                                  kMaxThetaFileBytes));
  }
  std::string content;
  char buffer[65536];
  for (;;) {
    const ssize_t n = ::read(opened.fd, buffer, sizeof buffer);
    if (n > 0) {
      content.append(buffer, static_cast<std::size_t>(n));
      if (content.size() > kMaxThetaFileBytes) {
        ::close(opened.fd);
        return refuse("",
                      fmt::format("more than a Theta file can be ({} bytes)", kMaxThetaFileBytes));
      }
    } else if (n == 0) {
      break;
    } else if (errno != EINTR) {
      const int error = errno;
      ::close(opened.fd);
      return refuse("", fmt::format("cannot read: {}", common::errno_text(error)));
    }
  }
  ::close(opened.fd);
  nlohmann::json doc;
  try {
    doc = nlohmann::json::parse(content);
  } catch (const nlohmann::json::exception& e) {
    std::string what = e.what();
    const auto end = what.find("] ");
    if (what.rfind("[json.exception", 0) == 0 && end != std::string::npos) what.erase(0, end + 2);
    return refuse("", fmt::format("is corrupt (not JSON: {}); ignoring it", what));
  }
  if (!doc.is_object()) {
    return refuse("", fmt::format("is not a ctracc Theta file (a JSON {}, not an object); "
                                  "ignoring it",
                                  doc.type_name()));
  }
  const auto format = doc.find("format");
  if (format == doc.end()) return refuse("format", "missing: not a ctracc Theta file");
  if (!format->is_string() || format->get_ref<const std::string&>() != kFormat) {
    return refuse("format", fmt::format("is {}, expected \"{}\": not a ctracc Theta file",
                                        json_text(*format), kFormat));
  }
  const auto version = doc.find("version");
  if (version == doc.end()) return refuse("version", "missing");
  if (!version->is_number_integer()) {
    return refuse("version",
                  fmt::format("is {}, expected the integer {}", json_text(*version), kVersion));
  }
  // Compared as the integer written: a get<int>() would wrap 4294967297 to 1.
  const bool supported = version->is_number_unsigned()
                             ? version->get<std::uint64_t>() == std::uint64_t{kVersion}
                             : version->get<std::int64_t>() == std::int64_t{kVersion};
  if (!supported) {
    return refuse("version",
                  fmt::format("{} is not supported (expected {})", version->dump(), kVersion));
  }
  const auto saved_at = doc.find("saved_unix_s");
  if (saved_at != doc.end() && !saved_at->is_number_integer()) {
    return refuse("saved_unix_s", fmt::format("is {}, expected an integer number of seconds",
                                              json_text(*saved_at)));
  }
  const auto saved = doc.find("fingerprint");
  if (saved == doc.end()) return refuse("fingerprint", "missing");
  if (!saved->is_string()) {
    return refuse("fingerprint", fmt::format("is {}, expected a string", json_text(*saved)));
  }
  if (saved->get_ref<const std::string&>() != fingerprint) {
    return refuse("fingerprint",
                  fmt::format("{} was saved for another controller layout (now {}); starting from "
                              "theta_initial",
                              json_text(*saved), fingerprint));
  }
  const auto bases = doc.find("rule_bases");
  if (bases == doc.end()) return refuse("rule_bases", "missing");
  if (!bases->is_array()) {
    return refuse("rule_bases", fmt::format("is {}, expected a list", json_text(*bases)));
  }
  if (bases->size() != sizes.size()) {
    return refuse("rule_bases", fmt::format("holds {} rule bases, the controller has {}",
                                            bases->size(), sizes.size()));
  }
  std::vector<Eigen::VectorXd> theta;
  for (std::size_t b = 0; b < bases->size(); ++b) {
    const nlohmann::json& base = (*bases)[b];
    const std::string at = fmt::format("rule_bases[{}]", b);
    if (!base.is_object()) {
      return refuse(at, fmt::format("is {}, expected an object", json_text(base)));
    }
    const auto values = base.find("theta");
    if (values == base.end()) return refuse(at + ".theta", "missing");
    if (!values->is_array()) {
      return refuse(at + ".theta", fmt::format("is {}, expected a list", json_text(*values)));
    }
    if (values->size() != sizes[b]) {
      return refuse(at + ".theta", fmt::format("holds {} values, the controller's rule base has "
                                               "{} rules",
                                               values->size(), sizes[b]));
    }
    const auto rules = base.find("rules");
    if (rules == base.end()) return refuse(at + ".rules", "missing");
    if (!rules->is_number_unsigned() || rules->get<std::uint64_t>() != values->size()) {
      return refuse(at + ".rules", fmt::format("is {}, but theta holds {} values",
                                               json_text(*rules), values->size()));
    }
    Eigen::VectorXd t(static_cast<Eigen::Index>(values->size()));
    for (std::size_t l = 0; l < values->size(); ++l) {
      const nlohmann::json& value = (*values)[l];
      const double v = value.is_number() ? value.get<double>() : std::nan("");
      if (!std::isfinite(v) || v < 0.0) {
        return refuse(fmt::format("{}.theta[{}]", at, l),
                      fmt::format("is {} (not a finite number >= 0)", json_text(value)));
      }
      t[static_cast<Eigen::Index>(l)] = v;
    }
    theta.push_back(std::move(t));
  }
  std::size_t count = 0;
  for (const auto& t : theta) count += static_cast<std::size_t>(t.size());
  result.reason = fmt::format("Θ restored from {} ({} rule base{}, {} values)", file, theta.size(),
                              theta.size() == 1 ? "" : "s", count);
  result.theta = std::move(theta);
  return result;
}

void ThetaStore::save(const control::Ctracc& controller) const {
  save(control::controller_fingerprint(controller), control::controller_theta(controller));
}

ThetaLoadResult ThetaStore::restore(control::Ctracc& controller) const {
  std::vector<std::size_t> sizes;
  for (std::size_t i = 0; i < controller.rule_base_count(); ++i) {
    sizes.push_back(controller.rule_base(i).rule_count());
  }
  ThetaLoadResult result = load(control::controller_fingerprint(controller), sizes);
  if (!result) return result;
  try {
    result.clipped = control::set_controller_theta(controller, *result.theta);
    result.theta = control::controller_theta(controller);  // as applied, capped
  } catch (const std::exception& e) {
    result.reason = fmt::format("{}: rule_bases: not restored: {}", path(), e.what());
    result.theta.reset();
    return result;
  }
  if (result.clipped > 0) {
    result.reason += fmt::format("; {} values above theta_max capped to it", result.clipped);
  }
  return result;
}

}  // namespace ctracc::app
