// Daemon::sdo — `ctraccctl sdo read|write` (docs/OPERATIONS.md, "SDO access"): one SDO transfer
// to one CiA 402 drive, run by the bus on the loop thread (hal::SdoService), while the loop is
// not driving the arm: reads while disabled or faulted, writes while disabled. The caller holds
// control_mutex_ for the whole transfer, so no enable can start in the middle of a write (an
// estop still can: it does not take the mutex).

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <thread>

#include "ctracc/app/daemon.hpp"
#include "ctracc/app/sdo_value.hpp"
#include "ctracc/hal/protocol/sdo.hpp"
#include "ctracc/hal/protocol/sdo_transfer.hpp"
#include "ctracc/hal/sdo_service.hpp"

namespace ctracc::app {

namespace canopen = hal::protocol::canopen;

namespace {

nlohmann::json refusal(const std::string& message) {
  return {{"ok", false}, {"error", message}};
}

}  // namespace

nlohmann::json Daemon::sdo(const nlohmann::json& request) {
  hal::SdoService* service = bus_->sdo_service();
  if (service == nullptr) {
    return refusal(
        "no SDO access with hal.type sim (the simulated drives have no object "
        "dictionary; ctracc-plantd's drives do)");
  }
  const std::string op = request.value("op", std::string());
  if (op != "read" && op != "write") return refusal("sdo: \"op\" must be \"read\" or \"write\"");
  const LoopView v = snapshot_.read();
  if (!loop_running_.load()) return refusal("the loop is not running");
  const bool allowed =
      v.state == DaemonState::kDisabled || (op == "read" && v.state == DaemonState::kFaulted);
  if (!allowed) {
    return refusal(fmt::format("cannot sdo {} while {} (disable first{})", op, to_string(v.state),
                               op == "read" ? "; reads are allowed while faulted too" : ""));
  }

  // Which drive: a joint name, or a node-ID (and its interface when two buses have it).
  const hal::SocketCanBusOptions& bus = config_.hal.socketcan;
  const std::vector<std::string> names = config_.nominal.joint_names();
  std::vector<std::size_t> matches;
  std::string wanted;
  if (request.contains("joint")) {
    if (!request["joint"].is_string()) return refusal("sdo: \"joint\" must be a joint name");
    wanted = request["joint"].get<std::string>();
    for (std::size_t k = 0; k < names.size(); ++k) {
      if (names[k] == wanted) matches.push_back(k);
    }
    if (matches.empty()) {
      return refusal(
          fmt::format("sdo: no joint '{}' (joints: {})", wanted, fmt::join(names, ", ")));
    }
  } else if (request.contains("node")) {
    if (!request["node"].is_number_integer()) return refusal("sdo: \"node\" must be a node-ID");
    const auto node = request["node"].get<long long>();
    const std::string iface = request.value("interface", std::string());
    wanted =
        iface.empty() ? fmt::format("node {}", node) : fmt::format("node {} on {}", node, iface);
    for (std::size_t k = 0; k < bus.joints.size(); ++k) {
      const hal::SocketCanJointOptions& j = bus.joints[k];
      if (j.protocol == hal::DriveProtocol::kCia402 && j.node_id == node &&
          (iface.empty() || j.interface == iface)) {
        matches.push_back(k);
      }
    }
    if (matches.empty()) return refusal(fmt::format("sdo: no CiA 402 drive is {}", wanted));
    if (matches.size() > 1) {
      return refusal(
          fmt::format("sdo: {} is on more than one interface (give the interface)", wanted));
    }
  } else {
    return refusal("sdo: name the drive with \"joint\" or \"node\"");
  }
  const std::size_t joint = matches.front();
  if (joint >= bus.joints.size() || bus.joints[joint].protocol != hal::DriveProtocol::kCia402) {
    return refusal(
        fmt::format("sdo: joint '{}' is not a CiA 402 drive (MIT actuators have no "
                    "object dictionary)",
                    names[joint]));
  }
  const hal::SocketCanJointOptions& drive = bus.joints[joint];

  if (!request.contains("index") || !request["index"].is_number_integer() ||
      request["index"].get<long long>() < 0 || request["index"].get<long long>() > 0xFFFF) {
    return refusal("sdo: \"index\" must be 0 to 65535 (FFFFh)");
  }
  const long long sub_value = request.value("sub", 0LL);
  if (sub_value < 0 || sub_value > 0xFF) return refusal("sdo: \"sub\" must be 0 to 255 (FFh)");
  const auto index = static_cast<std::uint16_t>(request["index"].get<long long>());
  const auto sub = static_cast<std::uint8_t>(sub_value);
  SdoValueType type = SdoValueType::kAuto;
  canopen::SdoClientTransfer transfer;
  try {
    type = parse_sdo_type(request.value("type", std::string("auto")));
    if (op == "read") {
      transfer.begin_upload(index, sub);
    } else {
      if (!request.contains("value")) return refusal("sdo write: no \"value\"");
      const std::vector<std::uint8_t> bytes = encode_sdo_value(type, request["value"]);
      transfer.begin_download(index, sub, bytes.data(), bytes.size());
    }
  } catch (const std::invalid_argument& e) {
    return refusal(fmt::format("sdo {}: {}", op, e.what()));
  }
  const std::string what = fmt::format("SDO {} {:04X}h:{:02X}h of joint '{}' (node {} on {})", op,
                                       index, sub, names[joint], drive.node_id, drive.interface);

  const double answer_timeout_s = bus.response_timeout_s;
  if (!service->submit_sdo(joint, transfer, answer_timeout_s)) {
    return refusal(what + ": another SDO transfer is under way");
  }
  // Every answer is due within answer_timeout_s of its request (the bus aborts the transfer
  // otherwise); the whole transfer has at most one request per 7 bytes of the buffer and two.
  const auto limit = std::chrono::duration<double>(
      answer_timeout_s * (3.0 + canopen::kMaxSdoTransferBytes / 7.0) + 1.0);
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::duration_cast<std::chrono::steady_clock::duration>(limit);
  canopen::SdoClientTransfer result;
  bool timed_out = false;
  bool collected = false;
  while (!(collected = service->collect_sdo(result, timed_out))) {
    if (std::chrono::steady_clock::now() > deadline) {
      if (service->cancel_sdo()) return refusal(what + ": the loop did not take the request");
      return refusal(what + ": did not end in time");  // collected by the next submit's caller
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  if (timed_out) {
    return refusal(fmt::format("{}: no answer within {:g} s (aborted with 05040000h)", what,
                               answer_timeout_s));
  }
  if (result.abort_code() != 0) {
    return refusal(fmt::format("{}: {} with {:08X}h ({})", what,
                               result.aborted_by_server() ? "aborted by the drive" : "aborted",
                               result.abort_code(), result.failure()));
  }
  spdlog::info("{}: done", what);
  nlohmann::json reply = {{"ok", true},
                          {"joint", names[joint]},
                          {"node", drive.node_id},
                          {"interface", drive.interface},
                          {"index", index},
                          {"sub", sub},
                          {"op", op}};
  if (op == "read") {
    try {
      reply["value"] = decode_sdo_value(type, result.data(), result.size());
    } catch (const std::invalid_argument& e) {
      return refusal(fmt::format("{}: {}", what, e.what()));
    }
    reply["type"] = to_string(type);
    reply["size"] = result.size();
    reply["bytes"] = sdo_bytes_text(result.data(), result.size());
  }
  return reply;
}

}  // namespace ctracc::app
