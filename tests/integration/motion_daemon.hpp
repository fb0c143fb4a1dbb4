#pragma once
// The motion tests' daemon (tests/integration/daemon_motion_test.cpp, daemon_teach_test.cpp):
// ctraccd as a process on the sim HAL with a DaemonYaml, its commands, and its telemetry log
// read back as rows.

#include <gtest/gtest.h>
#include <unistd.h>

#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "daemon_process.hpp"
#include "daemon_yaml.hpp"

namespace ctracc::test {

using nlohmann::json;

inline std::string temp_dir(const std::string& prefix, const std::string& name) {
  const std::string dir =
      ::testing::TempDir() + "/ctraccd_" + prefix + "_" + name + "_" + std::to_string(::getpid());
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

// The telemetry log: t, then per joint qd, q, dqd, dq, tau, rho, then the state.
struct Row {
  double t;
  double qd[2], q[2], dqd[2], dq[2], tau[2];
  std::string state;
};

inline std::vector<Row> read_log(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);  // header
  std::vector<Row> rows;
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::vector<double> v;
    for (std::string c; std::getline(ss, c, ',');) v.push_back(std::atof(c.c_str()));
    if (v.size() < 13) continue;
    Row r{};
    r.t = v[0];
    r.state = line.substr(line.rfind(',') + 1);
    for (int j = 0; j < 2; ++j) {
      r.qd[j] = v[1 + 6 * j];
      r.q[j] = v[2 + 6 * j];
      r.dqd[j] = v[3 + 6 * j];
      r.dq[j] = v[4 + 6 * j];
      r.tau[j] = v[5 + 6 * j];
    }
    rows.push_back(r);
  }
  return rows;
}

struct MotionDaemon {
  MotionDaemon(const std::string& name, const DaemonYaml& y)
      : dir(temp_dir("motion", name)),
        process((ctracc::test::write_daemon_yaml(dir + "/ctracc.yaml", y), dir + "/ctracc.yaml"),
                dir) {}
  std::string dir;
  DaemonProcess process;
  json request(const json& r) const { return process.request(r); }
  json move(const json& to, double duration_s = 0.0) const {
    json r = {{"cmd", "move"}, {"to", to}};
    if (duration_s > 0.0) r["duration_s"] = duration_s;
    return request(r);
  }
  double loop_time() const { return process.command("status")["loop_time_s"].get<double>(); }
  std::vector<Row> stop_and_read_log() {
    process.signal(SIGTERM);
    EXPECT_EQ(process.wait_exit(60), 0) << process.file("stderr.txt");
    return read_log(dir + "/log.csv");
  }
};

}  // namespace ctracc::test
