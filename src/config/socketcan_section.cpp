// `hal.socketcan` -> hal::SocketCanBusOptions and `hal.plantd` -> sim::DriveEmulatorSettings.
// Every key is read through YamlMap (unknown keys refused, FILE: key.path: reason); the result
// is then checked by hal::plan_bus() (CAN-ID collisions, PDO maps, ranges), the plan the bus is
// built from, and by its worst-case bus-load estimate at the loop rate.

#include "socketcan_section.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <stdexcept>

#include "ctracc/hal/protocol/cia402_objects.hpp"
#include "ctracc/hal/protocol/cob_id.hpp"

namespace ctracc::config::detail {
namespace {

namespace cia402 = hal::protocol::cia402;
namespace mit = hal::protocol::mit;

std::optional<cia402::Object> object_by_name(const std::string& name) {
  for (std::size_t i = 0; i < cia402::kObjectCount; ++i) {
    const auto o = static_cast<cia402::Object>(i);
    if (name == cia402::object_info(o).name) return o;
  }
  return std::nullopt;
}

std::string object_names(bool transmit) {
  std::string s;
  for (std::size_t i = 0; i < cia402::kObjectCount; ++i) {
    const cia402::ObjectInfo& info = cia402::object_info(static_cast<cia402::Object>(i));
    if (info.host_to_drive == transmit) continue;
    s += (s.empty() ? "" : ", ") + std::string(info.name);
  }
  return s;
}

// One PDO: {number, cob_id, entries: [name, ...] or [{object, offset}, ...]}. Names without an
// offset are packed one after the other.
cia402::PdoConfig read_pdo(YamlMap p, bool transmit) {
  cia402::PdoConfig c;
  c.number = static_cast<std::uint8_t>(p.integer_in("number", 1, 1, 4));
  c.cob_id = static_cast<std::uint32_t>(p.integer_in("cob_id", 0, 0, 0x7FF));
  const YAML::Node entries = p.node("entries");
  if (!entries.IsDefined() || !entries.IsSequence() || entries.size() == 0) {
    p.fail("entries",
           fmt::format("expected a non-empty list of objects ({})", object_names(transmit)));
  }
  unsigned offset = 0;
  for (std::size_t k = 0; k < entries.size(); ++k) {
    std::string name;
    std::optional<long> at;
    if (entries[k].IsScalar()) {
      name = entries[k].Scalar();
    } else {
      YamlMap e(entries[k], p.file(), p.key_path(fmt::format("entries[{}]", k)));
      name = e.string("object");
      if (e.has("offset")) at = e.integer_in("offset", 0, 0, 7);
      e.finish();
    }
    const std::optional<cia402::Object> o = object_by_name(name);
    if (!o || cia402::object_info(*o).host_to_drive == transmit) {
      p.fail("entries", fmt::format("'{}' is not an object of a{} ({})", name,
                                    transmit ? " TPDO" : "n RPDO", object_names(transmit)));
    }
    if (at) offset = static_cast<unsigned>(*at);
    c.entries.push_back({*o, static_cast<std::uint8_t>(offset)});
    offset += cia402::object_info(*o).bytes;
  }
  p.finish();
  return c;
}

std::vector<cia402::PdoConfig> read_pdo_list(YamlMap& layout, const std::string& key,
                                             bool transmit) {
  std::vector<cia402::PdoConfig> out;
  const YAML::Node list = layout.node(key);
  if (!list.IsDefined() || !list.IsSequence() || list.size() == 0) {
    layout.fail(key, "expected a non-empty list of PDOs {number, cob_id, entries}");
  }
  if (list.size() > 4) layout.fail(key, "at most 4 PDOs");
  for (std::size_t k = 0; k < list.size(); ++k) {
    out.push_back(read_pdo(
        YamlMap(list[k], layout.file(), layout.key_path(fmt::format("{}[{}]", key, k))), transmit));
  }
  return out;
}

cia402::PdoLayout read_pdo_layout_as_written(YamlMap& c, const cia402::PdoLayout& fallback) {
  const YAML::Node n = c.node("pdo");
  if (!n.IsDefined() || n.IsNull()) return fallback;
  if (n.IsScalar()) {
    const std::string name = c.choice("pdo", "full", {"full", "compact", "minimal"});
    return name == "compact"   ? cia402::PdoLayout::compact()
           : name == "minimal" ? cia402::PdoLayout::minimal()
                               : cia402::PdoLayout::full();
  }
  YamlMap layout(n, c.file(), c.key_path("pdo"));
  cia402::PdoLayout l;
  l.rpdos = read_pdo_list(layout, "rpdos", false);
  l.tpdos = read_pdo_list(layout, "tpdos", true);
  layout.finish();
  return l;
}

std::string pdo_list_text(const std::vector<cia402::PdoConfig>& list) {
  std::string s = "[";
  for (std::size_t k = 0; k < list.size(); ++k) {
    s += fmt::format("{}{{number: {}, cob_id: {}, entries: [", k == 0 ? "" : ", ", list[k].number,
                     list[k].cob_id);
    for (std::size_t e = 0; e < list[k].entries.size(); ++e) {
      s += fmt::format("{}{{object: {}, offset: {}}}", e == 0 ? "" : ", ",
                       cia402::object_info(list[k].entries[e].object).name,
                       list[k].entries[e].offset);
    }
    s += "]}";
  }
  return s + "]";
}

// `pdo`: full | compact | minimal, or a mapping {rpdos: [...], tpdos: [...]}. The effective
// layout is recorded as the custom form, whichever way it was written.
cia402::PdoLayout read_pdo_layout(YamlMap& c, const cia402::PdoLayout& fallback) {
  cia402::PdoLayout layout = read_pdo_layout_as_written(c, fallback);
  c.record("pdo", fmt::format("{{rpdos: {}, tpdos: {}}}", pdo_list_text(layout.rpdos),
                              pdo_list_text(layout.tpdos)));
  return layout;
}

hal::protocol::JointUnits read_units(YamlMap u, const hal::protocol::JointUnits& fb) {
  hal::protocol::JointUnits units = fb;
  units.counts_per_rev = u.number_in("counts_per_rev", fb.counts_per_rev, 0.0, 1e12, true);
  units.velocity_counts_per_rev =
      u.number_in("velocity_counts_per_rev", fb.velocity_counts_per_rev, 0.0, 1e12);
  units.gear_ratio = u.number_in("gear_ratio", fb.gear_ratio, 0.0, 1e6, true);
  units.direction = static_cast<int>(u.integer_in("direction", fb.direction, -1, 1));
  if (units.direction == 0) u.fail("direction", "must be 1 or -1");
  units.offset_rad = u.number("offset_rad", fb.offset_rad);
  units.rated_torque_Nm = u.number_in("rated_torque_Nm", fb.rated_torque_Nm, 0.0, 1e6);
  u.finish();
  return units;
}

hal::Cia402Options read_cia402(YamlMap c, const hal::Cia402Options& fb) {
  hal::Cia402Options o = fb;
  o.pdo = read_pdo_layout(c, fb.pdo);
  o.configure_pdos = c.boolean("configure_pdos", fb.configure_pdos);
  o.check_device_type = c.boolean("check_device_type", fb.check_device_type);
  o.reset_communication = c.boolean("reset_communication", fb.reset_communication);
  o.fault_reset = c.boolean("fault_reset", fb.fault_reset);
  // 1017h and 1016h hold milliseconds in 16 bits.
  o.heartbeat_period_s = c.number_in("heartbeat_period_s", fb.heartbeat_period_s, 0.0, 65.535);
  o.heartbeat_timeout_s = c.number_in("heartbeat_timeout_s", fb.heartbeat_timeout_s, 0.0, 600.0);
  o.host_heartbeat_timeout_s =
      c.number_in("host_heartbeat_timeout_s", fb.host_heartbeat_timeout_s, 0.0, 65.535);
  o.consumer_subindex =
      static_cast<std::uint8_t>(c.integer_in("consumer_subindex", fb.consumer_subindex, 1, 127));
  // 605Ah / 605Ch (INTEGER16): CiA 402-2 defines 0..8 and 0..1, negative codes are the
  // manufacturer's. Written at start unless write_option_codes is false (a drive without
  // 605Ch, an optional object, would abort the download).
  const bool write = c.boolean("write_option_codes", fb.quick_stop_option_code.has_value());
  const auto quick = static_cast<std::int16_t>(
      c.integer_in("quick_stop_option_code", fb.quick_stop_option_code.value_or(2), -32768, 8));
  const auto disable = static_cast<std::int16_t>(c.integer_in(
      "disable_operation_option_code", fb.disable_operation_option_code.value_or(1), -32768, 1));
  o.quick_stop_option_code = write ? std::optional<std::int16_t>(quick) : std::nullopt;
  o.disable_operation_option_code = write ? std::optional<std::int16_t>(disable) : std::nullopt;
  c.finish();
  return o;
}

mit::Ranges read_ranges(YamlMap r, const mit::Ranges& fb) {
  mit::Ranges g = fb;
  const auto pair = [&](const char* lo_key, const char* hi_key, double& lo, double& hi) {
    lo = r.number(lo_key, lo);
    hi = r.number(hi_key, hi);
    if (!(lo < hi)) r.fail(lo_key, fmt::format("{:g} must be below {} = {:g}", lo, hi_key, hi));
  };
  pair("p_min_rad", "p_max_rad", g.p_min_rad, g.p_max_rad);
  pair("v_min_rad_s", "v_max_rad_s", g.v_min_rad_s, g.v_max_rad_s);
  pair("kp_min", "kp_max", g.kp_min, g.kp_max);
  pair("kd_min", "kd_max", g.kd_min, g.kd_max);
  pair("t_min_Nm", "t_max_Nm", g.t_min_Nm, g.t_max_Nm);
  // What the daemon itself sends (SocketCanBus::write and its stop frames): position 0,
  // velocity 0, kp 0, kd 0 and a torque of either sign, 0 in every stop frame. Each must be
  // inside its range, or the encoder clamps it to something else: a kp_min above 0 would be a
  // spring, a torque range without 0 a torque in the zero-torque frame. kp and kd are sent as
  // code 0, which decodes to exactly 0 only when the range starts at 0.
  const auto contains_zero = [&](const char* lo_key, const char* hi_key, double lo, double hi,
                                 const char* what) {
    if (lo > 0.0) {
      r.fail(lo_key, fmt::format("{:g} is above 0: the range must contain the {} 0 the daemon "
                                 "sends",
                                 lo, what));
    }
    if (hi < 0.0) {
      r.fail(hi_key, fmt::format("{:g} is below 0: the range must contain the {} 0 the daemon "
                                 "sends",
                                 hi, what));
    }
  };
  contains_zero("p_min_rad", "p_max_rad", g.p_min_rad, g.p_max_rad, "position");
  contains_zero("v_min_rad_s", "v_max_rad_s", g.v_min_rad_s, g.v_max_rad_s, "velocity");
  const auto starts_at_zero = [&](const char* key, double lo, const char* what) {
    if (lo != 0.0) {
      r.fail(key, fmt::format("{:g}: must be 0; the daemon commands torque only, sending {} 0, "
                              "which is exact (code 0) only when the range starts at 0",
                              lo, what));
    }
  };
  starts_at_zero("kp_min", g.kp_min, "kp");
  starts_at_zero("kd_min", g.kd_min, "kd");
  if (!(g.t_min_Nm < 0.0)) {
    r.fail("t_min_Nm", fmt::format("{:g} N m: must be below 0 (the controller commands torques of "
                                   "both signs, and 0 in every stop frame)",
                                   g.t_min_Nm));
  }
  if (!(g.t_max_Nm > 0.0)) {
    r.fail("t_max_Nm", fmt::format("{:g} N m: must be above 0 (the controller commands torques of "
                                   "both signs, and 0 in every stop frame)",
                                   g.t_max_Nm));
  }
  r.finish();
  return g;
}

hal::MitOptions read_mit(YamlMap m, const hal::MitOptions& fb) {
  hal::MitOptions o = fb;
  o.master_id = static_cast<std::uint32_t>(m.integer_in("master_id", fb.master_id, 0, 0x7FF));
  o.set_zero_on_start = m.boolean("set_zero_on_start", fb.set_zero_on_start);
  o.ranges = read_ranges(m.map("ranges"), fb.ranges);
  m.finish();
  return o;
}

// One joint (or `joint_defaults`, where node_id is not allowed).
hal::SocketCanJointOptions read_joint(YamlMap j, const hal::SocketCanJointOptions& fb,
                                      bool defaults) {
  hal::SocketCanJointOptions o = fb;
  o.interface = j.string("interface", fb.interface);
  if (o.interface.empty()) j.fail("interface", "must not be empty");
  if (defaults) {
    j.node("node_id");
    if (j.has("node_id")) j.fail("node_id", "give node IDs per joint, not in joint_defaults");
  } else {
    o.node_id = static_cast<std::uint8_t>(j.integer_in("node_id", fb.node_id, 1, 255));
  }
  const std::string protocol = j.choice("protocol", hal::to_string(fb.protocol), {"cia402", "mit"});
  o.protocol = protocol == "mit" ? hal::DriveProtocol::kMit : hal::DriveProtocol::kCia402;
  if (!defaults && o.protocol == hal::DriveProtocol::kCia402 &&
      !hal::protocol::canopen::is_valid_node_id(o.node_id)) {
    j.fail("node_id", fmt::format("{} is not a CANopen node-ID (1..127)", o.node_id));
  }
  o.units = read_units(j.map("units"), fb.units);
  if (!defaults) {
    const char* other = o.protocol == hal::DriveProtocol::kMit ? "cia402" : "mit";
    if (j.has(other)) j.fail(other, fmt::format("only with protocol: {}", other));
  }
  o.cia402 = read_cia402(j.map("cia402"), fb.cia402);
  o.mit = read_mit(j.map("mit"), fb.mit);
  j.finish();
  return o;
}

}  // namespace

hal::SocketCanBusOptions read_socketcan_section(YamlMap m, std::size_t n, double loop_rate_hz) {
  hal::SocketCanBusOptions o;
  o.loop_rate_hz = loop_rate_hz;

  const YAML::Node ifaces = m.node("interfaces");
  if (ifaces.IsDefined() && !ifaces.IsNull()) {
    if (!ifaces.IsSequence() || ifaces.size() == 0)
      m.fail("interfaces", "expected a list of {name, bitrate_bps, fd}");
    for (std::size_t k = 0; k < ifaces.size(); ++k) {
      YamlMap i(ifaces[k], m.file(), m.key_path(fmt::format("interfaces[{}]", k)));
      hal::SocketCanInterfaceOptions io;
      io.name = i.string("name");
      if (io.name.empty() || io.name.size() > 15)
        i.fail("name", "an interface name has 1 to 15 characters (IFNAMSIZ)");
      for (const auto& other : o.interfaces) {
        if (other.name == io.name) i.fail("name", fmt::format("'{}' is listed twice", io.name));
      }
      // ISO 11898-1: at most 1 Mbit/s in the arbitration phase (the nominal bit rate of FD).
      io.bitrate_bps = i.number_in("bitrate_bps", io.bitrate_bps, 10e3, 1e6);
      io.fd_frames = i.boolean("fd", io.fd_frames);
      i.finish();
      o.interfaces.push_back(io);
    }
  }
  std::string interfaces = "[";
  for (const hal::SocketCanInterfaceOptions& io : o.interfaces) {
    interfaces += fmt::format("{}{{name: {}, bitrate_bps: {:.17g}, fd: {}}}",
                              interfaces.size() == 1 ? "" : ", ", io.name, io.bitrate_bps,
                              io.fd_frames ? "true" : "false");
  }
  m.record("interfaces", interfaces + "]");
  o.max_bus_utilization = m.number_in("max_bus_utilization", o.max_bus_utilization, 0.0, 1.0, true);
  o.host_node_id = static_cast<std::uint8_t>(m.integer_in("host_node_id", o.host_node_id, 1, 127));
  o.host_heartbeat_period_s =
      m.number_in("host_heartbeat_period_s", o.host_heartbeat_period_s, 0.0, 65.535);
  o.response_timeout_s = m.number_in("response_timeout_s", o.response_timeout_s, 0.0, 60.0, true);
  o.enable_timeout_s = m.number_in("enable_timeout_s", o.enable_timeout_s, 0.0, 60.0, true);
  o.receive_buffer_bytes = static_cast<int>(
      m.integer_in("receive_buffer_kib", o.receive_buffer_bytes / 1024, 4, 65536) * 1024);
  o.kernel_timestamps = m.boolean("kernel_timestamps", o.kernel_timestamps);

  hal::SocketCanJointOptions defaults;
  defaults.interface = o.interfaces.empty() ? "can0" : o.interfaces.front().name;
  // Written at start by default: a quick stop on the quick stop ramp, a disable that slows down
  // on the slow down ramp before the power stage goes off (and the brake closes).
  defaults.cia402.quick_stop_option_code = 2;
  defaults.cia402.disable_operation_option_code = 1;
  defaults = read_joint(m.map("joint_defaults"), defaults, true);

  const YAML::Node joints = m.node("joints");
  if (joints.IsDefined() && !joints.IsNull()) {
    if (!joints.IsSequence() || joints.size() != n) {
      m.fail("joints", fmt::format("expected a list of {} drives, one per robot joint in the "
                                   "order of robot.joints",
                                   n));
    }
  }
  for (std::size_t k = 0; k < n; ++k) {
    hal::SocketCanJointOptions fb = defaults;
    fb.node_id = static_cast<std::uint8_t>(k + 1);  // default: the joint's number
    const YAML::Node entry = joints.IsDefined() && joints.IsSequence() ? joints[k] : YAML::Node();
    // Read for every joint, present or not: its effective values are recorded either way.
    YamlMap j(entry, m.file(), m.key_path(fmt::format("joints[{}]", k)), m.values());
    hal::SocketCanJointOptions jo = read_joint(j, fb, false);
    if (!o.interfaces.empty() &&
        std::none_of(o.interfaces.begin(), o.interfaces.end(),
                     [&](const auto& i) { return i.name == jo.interface; })) {
      j.fail("interface", fmt::format("'{}' is not in hal.socketcan.interfaces", jo.interface));
    }
    o.joints.push_back(std::move(jo));
  }
  for (std::size_t k = 0; k < o.interfaces.size(); ++k) {
    const std::string& name = o.interfaces[k].name;
    if (std::none_of(o.joints.begin(), o.joints.end(),
                     [&](const auto& j) { return j.interface == name; })) {
      throw ConfigError(m.file(), m.key_path(fmt::format("interfaces[{}]", k)),
                        fmt::format("no joint uses interface '{}'", name));
    }
  }
  m.finish();

  // What only the bus plan can tell: CAN-ID collisions, PDO maps, MIT ranges, heartbeat
  // periods, and the bus load.
  hal::BusPlan plan;
  try {
    plan = hal::plan_bus(o);
  } catch (const std::exception& e) {
    throw ConfigError(m.file(), m.path(), e.what());
  }
  for (const hal::InterfacePlan& ifc : plan.interfaces) {
    const hal::BusLoadCheck& c = ifc.load;
    if (!c.ok) {
      throw ConfigError(m.file(), m.path(),
                        c.message +
                            "; lower loop.rate_hz, use a smaller PDO layout (compact, "
                            "minimal) or put the joints on more interfaces");
    }
  }
  return o;
}

std::vector<hal::BusLoadCheck> socketcan_bus_load(const hal::SocketCanBusOptions& options) {
  std::vector<hal::BusLoadCheck> loads;
  for (const hal::InterfacePlan& ifc : hal::plan_bus(options).interfaces) loads.push_back(ifc.load);
  return loads;
}

sim::DriveEmulatorSettings read_plantd_section(YamlMap m, std::size_t n,
                                               const hal::SocketCanBusOptions& socketcan) {
  sim::DriveEmulatorSettings s;
  const auto index = static_cast<Eigen::Index>(n);
  const Eigen::VectorXd rated =
      m.vector("rated_torque_Nm", index, Eigen::VectorXd::Constant(index, 1.0));
  for (Eigen::Index i = 0; i < index; ++i) {
    if (!(rated[i] > 0.0) || rated[i] > 4294967.295)  // 6076h: UNSIGNED32 mN·m
      m.fail("rated_torque_Nm", "every value must be in (0, 4294967.295] N m");
  }
  s.rated_torque_Nm.assign(rated.data(), rated.data() + index);
  s.mit_timeout_s = m.number_in("mit_timeout_s", s.mit_timeout_s, 0.0, 60.0);
  s.brakes = m.boolean("brakes", s.brakes);
  s.brake_delay_s = m.number_in("brake_delay_s", s.brake_delay_s, 0.0, 10.0);

  YamlMap f = m.map("faults");
  sim::InjectedFaults& x = s.faults;
  x.seed = static_cast<std::uint64_t>(f.integer_in("seed", 1, 0, 1L << 62));
  const auto joint = [&](YamlMap& e) {
    if (!e.has("joint")) e.fail("joint", "required key is missing");
    return static_cast<int>(e.integer_in("joint", 1, 1, static_cast<long>(n)) - 1);
  };
  // Each fault is a mapping read whether present or not (its effective values are recorded
  // either way); the keys that select a joint or a time are required only when it is present.
  YamlMap drop = f.map("drop_replies");
  x.drop_fraction = drop.number_in("fraction", 0.0, 0.0, 1.0);
  x.drop_after_s = drop.number_in("after_s", 0.0, 0.0, 1e9);
  drop.finish();
  YamlMap delay = f.map("delay_replies");
  if (f.has("delay_replies") && !delay.has("delay_s"))
    delay.fail("delay_s", "required key is missing");
  x.delay_s = delay.number_in("delay_s", 0.0, 0.0, 10.0);
  x.delay_after_s = delay.number_in("after_s", 0.0, 0.0, 1e9);
  delay.finish();
  // The injections that only a CiA 402 drive can take name a CiA 402 joint.
  const auto cia402_joint = [&](YamlMap& e) {
    const int k = joint(e);
    if (static_cast<std::size_t>(k) < socketcan.joints.size() &&
        socketcan.joints[static_cast<std::size_t>(k)].protocol != hal::DriveProtocol::kCia402)
      e.fail("joint",
             fmt::format("joint {} is an MIT joint; this fault needs a CiA 402 drive", k + 1));
    return k;
  };
  // A mapping that is absent records its joint as "" (no joint), like silence and drive_fault.
  const auto no_joint = [](YamlMap& e) {
    e.node("joint");
    e.record("joint", "");
  };
  YamlMap silence = f.map("silence");
  if (f.has("silence")) {
    x.silent_joint = joint(silence);
  } else {
    no_joint(silence);
  }
  x.silent_from_power_on = silence.boolean("from_power_on", false);
  if (x.silent_from_power_on && silence.has("after_s"))
    silence.fail("after_s", "give after_s or from_power_on: true, not both");
  x.silent_after_s = silence.number_in("after_s", 0.0, 0.0, 1e9);
  silence.finish();
  YamlMap mute = f.map("mute_heartbeat");
  if (f.has("mute_heartbeat")) {
    x.mute_heartbeat_joint = cia402_joint(mute);
  } else {
    no_joint(mute);
  }
  x.mute_heartbeat_after_s = mute.number_in("after_s", 0.0, 0.0, 1e9);
  if (mute.has("for_s")) {
    x.mute_heartbeat_for_s = mute.number_in("for_s", 0.0, 0.0, 1e9);
    if (!(x.mute_heartbeat_for_s > 0.0)) mute.fail("for_s", "must be > 0");
  } else {
    mute.node("for_s");
    mute.record("for_s", "inf");
  }
  mute.finish();
  YamlMap stuck = f.map("mode_stuck");
  if (f.has("mode_stuck")) {
    x.mode_stuck_joint = cia402_joint(stuck);
  } else {
    no_joint(stuck);
  }
  stuck.finish();
  YamlMap sdo_abort = f.map("sdo_abort");
  if (f.has("sdo_abort")) {
    x.sdo_abort_joint = cia402_joint(sdo_abort);
    if (!sdo_abort.has("index")) sdo_abort.fail("index", "required key is missing");
  } else {
    no_joint(sdo_abort);
  }
  x.sdo_abort_index = static_cast<std::uint16_t>(sdo_abort.integer_in("index", 0, 0, 0xFFFF));
  if (f.has("sdo_abort") && x.sdo_abort_index == 0)
    sdo_abort.fail("index", "0 is no object index (1 ... FFFFh)");
  x.sdo_abort_code =
      static_cast<std::uint32_t>(sdo_abort.integer_in("code", x.sdo_abort_code, 1, 0xFFFFFFFFL));
  sdo_abort.finish();
  YamlMap device = f.map("device_type");
  if (f.has("device_type")) {
    x.device_type_joint = cia402_joint(device);
  } else {
    no_joint(device);
  }
  x.device_type =
      static_cast<std::uint32_t>(device.integer_in("value", x.device_type, 0, 0xFFFFFFFFL));
  device.finish();
  YamlMap fault = f.map("drive_fault");
  if (f.has("drive_fault")) {
    x.fault_joint = joint(fault);
  } else {
    fault.node("joint");
    fault.record("joint", "");
  }
  x.fault_after_s = fault.number_in("after_s", 0.0, 0.0, 1e9);
  x.fault_code = static_cast<std::uint16_t>(fault.integer_in("code", x.fault_code, 1, 0xFFFF));
  fault.finish();
  YamlMap stop = f.map("stop");
  if (f.has("stop")) {
    if (!stop.has("after_s")) stop.fail("after_s", "required key is missing");
    x.stop_after_s = stop.number_in("after_s", 0.0, 0.0, 1e9);
  } else {
    stop.node("after_s");
    stop.record("after_s", "inf");
  }
  stop.finish();
  f.finish();
  m.finish();
  return s;
}

}  // namespace ctracc::config::detail
