// Cost per frame of the CAN codecs (pure functions) and of one SocketCanBus tick over the
// in-memory transport (no kernel): what the protocol layer adds to a control tick.
#include <benchmark/benchmark.h>

#include <array>
#include <chrono>
#include <memory>

#include "ctracc/hal/can/memory_transport.hpp"
#include "ctracc/hal/protocol/cia402_state.hpp"
#include "ctracc/hal/protocol/mit.hpp"
#include "ctracc/hal/protocol/pdo.hpp"
#include "ctracc/hal/protocol/sdo.hpp"
#include "ctracc/hal/socketcan_bus.hpp"
#include "ctracc/sim/plant_drives.hpp"
#include "ctracc/sim/plant_drives_peer.hpp"
#include "emulated_drives.hpp"

namespace {

using namespace ctracc::hal;
namespace ds = protocol::cia402;
namespace co = protocol::canopen;
namespace mit = protocol::mit;

void BM_EncodeRpdo(benchmark::State& st) {
  const ds::PdoMap m = ds::make_pdo_map(ds::PdoLayout::full().rpdos[0], false, 5);
  ds::ObjectValues v;
  v.controlword = 0x0F;
  for (auto _ : st) {
    v.target_torque = static_cast<std::int16_t>(v.target_torque + 1);
    benchmark::DoNotOptimize(ds::encode_pdo(m, v));
  }
}
BENCHMARK(BM_EncodeRpdo);

void BM_DecodeTpdo(benchmark::State& st) {
  const ds::PdoMap m = ds::make_pdo_map(ds::PdoLayout::full().tpdos[0], true, 5);
  ds::ObjectValues v;
  v.statusword = 0x0237;
  v.position_actual = 123456;
  can::CanFrame f = ds::encode_pdo(m, v);
  for (auto _ : st) {
    ++f.data[2];
    ds::ObjectValues out;
    benchmark::DoNotOptimize(ds::decode_pdo(m, f, out));
    benchmark::DoNotOptimize(out);
  }
}
BENCHMARK(BM_DecodeTpdo);

void BM_StatuswordState(benchmark::State& st) {
  std::uint16_t sw = 0x0237;
  for (auto _ : st) {
    benchmark::DoNotOptimize(ds::state_from_statusword(sw));
    sw ^= 0x0010;
  }
}
BENCHMARK(BM_StatuswordState);

void BM_SdoResponseDecode(benchmark::State& st) {
  const can::CanFrame f = co::encode_sdo_response(
      5, co::SdoMessage{co::SdoCommand::kUploadResponse, 0x6076, 0, 4, 3000});
  for (auto _ : st) {
    std::uint8_t node = 0;
    co::SdoMessage m;
    benchmark::DoNotOptimize(co::decode_sdo_response(f, node, m));
    benchmark::DoNotOptimize(m);
  }
}
BENCHMARK(BM_SdoResponseDecode);

void BM_MitEncodeCommand(benchmark::State& st) {
  const mit::Ranges r;
  mit::Command c;
  for (auto _ : st) {
    c.torque_Nm += 1e-3;
    if (c.torque_Nm > 10) c.torque_Nm = -10;
    benchmark::DoNotOptimize(mit::encode_command(3, c, r));
  }
}
BENCHMARK(BM_MitEncodeCommand);

void BM_MitDecodeReplyAndUnwrap(benchmark::State& st) {
  const mit::Ranges r;
  can::CanFrame f = mit::encode_reply(0, 3, 1.0, 0.5, 0.2, r);
  mit::PositionUnwrapper u;
  for (auto _ : st) {
    ++f.data[2];
    mit::Reply out;
    benchmark::DoNotOptimize(mit::decode_reply(f, 0, r, out));
    benchmark::DoNotOptimize(u.update(out.position_code, r));
  }
}
BENCHMARK(BM_MitDecodeReplyAndUnwrap);

std::int64_t real_now() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

// One control tick of a six-axis arm at 1 kHz: three CiA 402 drives on each of two buses with
// the compact PDO layout (the full one does not fit three drives per bus at 1 kHz); read()
// drains 6 TPDOs, write() encodes 6 RPDOs and 2 SYNCs. The emulated drives of ctracc-plantd
// (sim::PlantDrives around a six-joint plant) answer each tick's frames outside the measured
// time: the figure is the bus's own cost, not the plant's integration at each SYNC.
void BM_BusTickSixCia402Joints(benchmark::State& st) {
  SocketCanBus::Options o;
  o.loop_rate_hz = 1000;
  for (std::uint8_t n = 1; n <= 6; ++n) {
    SocketCanJointOptions j;
    j.name = "j" + std::to_string(n);
    j.interface = n <= 3 ? "can0" : "can1";
    j.node_id = n;
    j.cia402.pdo = ds::PdoLayout::compact();
    o.joints.push_back(j);
  }
  ctracc::sim::PlantDrivesOptions d;
  d.joints = o.joints;
  d.interfaces = {"can0", "can1"};
  d.settings.rated_torque_Nm.assign(6, 2.0);
  d.max_step_s = 1e-3;
  ctracc::sim::PlantDrives drives(
      ctracc::hal::test_support::coaxial_plant(Eigen::VectorXd::Zero(6), Eigen::VectorXd::Zero(6)),
      d);
  ctracc::sim::PlantDrivesPeer peer(drives, &real_now);
  auto t =
      std::make_unique<can::MemoryTransport>(can::MemoryTransport::Options{{"can0", "can1"}, 256});
  t->set_peer(&peer);  // the start-up waits for answers inside send()
  can::MemoryTransport* link = t.get();
  drives.power_on(real_now());
  peer.poll(*link);
  SocketCanBus bus(o, std::move(t), &real_now);
  bus.start();
  link->set_peer(nullptr);
  link->clear_sent();
  JointState s(6);
  Eigen::VectorXd tau = Eigen::VectorXd::Constant(6, 0.3);
  std::array<can::CanFrame, 64> replies{};
  double ok = 0;
  for (auto _ : st) {
    const auto t0 = std::chrono::steady_clock::now();
    const BusStatus r = bus.read(s);
    benchmark::DoNotOptimize(r);
    benchmark::DoNotOptimize(bus.write(tau));
    const auto t1 = std::chrono::steady_clock::now();
    st.SetIterationTime(std::chrono::duration<double>(t1 - t0).count());
    if (r == BusStatus::kOk) ++ok;
    const std::int64_t now = real_now();
    for (const can::CanFrame& f : link->sent()) drives.on_frame(f, now);
    link->clear_sent();
    drives.poll(now);
    for (std::size_t n = drives.take_due(now, replies); n > 0; n = drives.take_due(now, replies)) {
      for (std::size_t i = 0; i < n; ++i) {
        replies[i].stamp_ns = now;
        link->inject(replies[i]);
      }
    }
  }
  st.counters["frames/tick"] = 6 + 2 + 6;
  st.counters["ok"] = benchmark::Counter(ok, benchmark::Counter::kAvgIterations);  // all fed back
  link->set_peer(&peer);
  bus.stop();
}
BENCHMARK(BM_BusTickSixCia402Joints)->UseManualTime();

}  // namespace

BENCHMARK_MAIN();
