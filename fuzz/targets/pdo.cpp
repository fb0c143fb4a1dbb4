// CiA 301 PDOs with a mapping taken from the input (make_pdo_map is the validation the config
// module relies on), then an arbitrary frame into decode_pdo(). Properties: make_pdo_map()
// either throws std::invalid_argument or returns a map whose objects fit 8 bytes without
// overlap; an accepted frame re-encodes to the same mapped bytes; encode -> decode is the
// identity on the mapped objects; the SDO configuration sequence and describe() work on every
// valid map.
#include "ctracc/hal/protocol/pdo.hpp"

#include <cstddef>
#include <cstdint>
#include <stdexcept>

#include "fuzz_support.hpp"

using namespace ctracc::hal;
using namespace ctracc::hal::protocol;
using namespace ctracc::hal::protocol::cia402;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  ctracc::fuzz::ByteReader in(data, size);
  // Mapping: node, direction, PDO number, COB-ID (0: pre-defined set), entry count (0..9),
  // then per entry object (0..kObjectCount, one past the end included) and byte offset.
  const std::uint8_t node = in.u8();
  const bool transmit = (in.u8() & 1) != 0;
  PdoConfig config;
  config.number = in.u8();
  config.cob_id = in.u16();
  const unsigned count = in.u8() % 10;
  for (unsigned i = 0; i < count; ++i) {
    PdoEntry e;
    e.object = static_cast<Object>(in.u8() % (kObjectCount + 1));
    e.offset = in.u8();
    config.entries.push_back(e);
  }
  PdoMap map;
  try {
    map = make_pdo_map(config, transmit, node);
  } catch (const std::invalid_argument&) {
    return 0;  // refused, with a message: the documented outcome
  }
  CTRACC_FUZZ_CHECK(map.count >= 1 && map.count <= PdoMap::kMaxEntries);
  CTRACC_FUZZ_CHECK(map.length >= 1 && map.length <= can::kClassicMaxLength);
  CTRACC_FUZZ_CHECK(map.cob_id <= can::kStandardIdMask);
  CTRACC_FUZZ_CHECK(map.transmit == transmit);
  unsigned used = 0;
  for (std::size_t i = 0; i < map.count; ++i) {
    const ObjectInfo& info = object_info(map.entries[i].object);
    CTRACC_FUZZ_CHECK(info.host_to_drive != transmit);
    CTRACC_FUZZ_CHECK(map.entries[i].offset + info.bytes <= map.length);
    const unsigned bytes = ((1u << info.bytes) - 1u) << map.entries[i].offset;
    CTRACC_FUZZ_CHECK((used & bytes) == 0);
    used |= bytes;
    if (i > 0) CTRACC_FUZZ_CHECK(map.entries[i - 1].offset < map.entries[i].offset);
  }
  const auto sdos = pdo_configuration_sdos(map);
  CTRACC_FUZZ_CHECK(sdos.size() >= 5u + map.count);
  CTRACC_FUZZ_CHECK(!describe(map).empty());

  const can::CanFrame frame = ctracc::fuzz::read_frame(in);
  ObjectValues values;
  const DecodeStatus s = decode_pdo(map, frame, values);
  CTRACC_FUZZ_CHECK(static_cast<unsigned>(s) <= static_cast<unsigned>(DecodeStatus::kBadValue));
  if (s == DecodeStatus::kOk) {
    CTRACC_FUZZ_CHECK(can::is_well_formed(frame));
    CTRACC_FUZZ_CHECK(frame.id == map.cob_id && frame.len == map.length);
    const can::CanFrame again = encode_pdo(map, values);
    CTRACC_FUZZ_CHECK(again.id == frame.id && again.len == frame.len);
    for (unsigned b = 0; b < map.length; ++b) {
      // Mapped bytes come back unchanged; unmapped gaps are encoded as zero.
      CTRACC_FUZZ_CHECK(again.data[b] == (((used >> b) & 1u) != 0 ? frame.data[b] : 0));
    }
    for (std::size_t i = 0; i < map.count; ++i) {
      CTRACC_FUZZ_CHECK(values.has(map.entries[i].object));
    }
  }

  // Values from the input through encode -> decode: the mapped objects come back exactly.
  ObjectValues v;
  v.controlword = in.u16();
  v.target_torque = static_cast<std::int16_t>(in.u16());
  v.statusword = in.u16();
  v.position_actual = static_cast<std::int32_t>(in.u32());
  v.velocity_actual = static_cast<std::int32_t>(in.u32());
  v.torque_actual = static_cast<std::int16_t>(in.u16());
  v.mode_display = static_cast<std::int8_t>(in.u8());
  v.error_code = in.u16();
  ObjectValues back;
  CTRACC_FUZZ_CHECK(decode_pdo(map, encode_pdo(map, v), back) == DecodeStatus::kOk);
  for (std::size_t i = 0; i < map.count; ++i) {
    switch (map.entries[i].object) {
      case Object::kControlword:
        CTRACC_FUZZ_CHECK(back.controlword == v.controlword);
        break;
      case Object::kTargetTorque:
        CTRACC_FUZZ_CHECK(back.target_torque == v.target_torque);
        break;
      case Object::kStatusword:
        CTRACC_FUZZ_CHECK(back.statusword == v.statusword);
        break;
      case Object::kPositionActual:
        CTRACC_FUZZ_CHECK(back.position_actual == v.position_actual);
        break;
      case Object::kVelocityActual:
        CTRACC_FUZZ_CHECK(back.velocity_actual == v.velocity_actual);
        break;
      case Object::kTorqueActual:
        CTRACC_FUZZ_CHECK(back.torque_actual == v.torque_actual);
        break;
      case Object::kModesOfOperationDisplay:
        CTRACC_FUZZ_CHECK(back.mode_display == v.mode_display);
        break;
      case Object::kErrorCode:
        CTRACC_FUZZ_CHECK(back.error_code == v.error_code);
        break;
    }
  }
  return 0;
}
