// The setpoint stream's wire format (docs/STREAMING.md): arbitrary datagrams decoded as a
// setpoint and as a state message. Properties: decode never throws; a datagram it accepts
// re-encodes to the same bytes (one datagram, one meaning), with the sizes the layout gives;
// a refusal always says why.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <span>
#include <vector>

#include "ctracc/client/stream_protocol.hpp"

using namespace ctracc::client;

namespace {

void require(bool ok) {
  if (!ok) std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::uint8_t> in(data, size);
  std::vector<std::uint8_t> again;
  Setpoint s;
  if (const std::string why = decode(in, s); why.empty()) {
    encode(s, again);
    require(again.size() == size && std::memcmp(again.data(), data, size) == 0);
  } else {
    require(!why.empty());
  }
  StateMessage m;
  if (const std::string why = decode(in, m); why.empty()) {
    encode(m, again);
    require(again.size() == state_bytes(m.q.size(), m.reason.size()));
    require(again.size() == size && std::memcmp(again.data(), data, size) == 0);
  }
  return 0;
}
