// The URDF loader on arbitrary text (load_urdf_string, the form load_urdf_file uses after its
// file checks): a chain or model::UrdfError naming the source ("fuzz.urdf: ..."); any other
// exception escapes and is a finding, as is every sanitizer report. The first input byte picks
// the base/tip options so that the explicit-chain paths are reached too.
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "ctracc/model/urdf_loader.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  ctracc::model::UrdfLoadOptions options;
  std::string_view text(reinterpret_cast<const char*>(data), size);
  // "#base tip\n" in front (not XML: a URDF cannot start with '#') names the chain's ends.
  if (text.starts_with('#')) {
    const auto eol = text.find('\n');
    const std::string_view head = text.substr(1, eol == std::string_view::npos ? 0 : eol - 1);
    const auto space = head.find(' ');
    options.base_link = std::string(head.substr(0, space));
    if (space != std::string_view::npos) options.tip_link = std::string(head.substr(space + 1));
    text.remove_prefix(eol == std::string_view::npos ? text.size() : eol + 1);
  }
  try {
    const ctracc::model::Chain chain =
        ctracc::model::load_urdf_string(std::string(text), "fuzz.urdf", options);
    CTRACC_FUZZ_CHECK(chain.dof() >= 1);
  } catch (const ctracc::model::UrdfError& e) {
    CTRACC_FUZZ_CHECK(std::string_view(e.what()).starts_with("fuzz.urdf"));
  }
  return 0;
}
