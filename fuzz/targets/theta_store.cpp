// The Θ file reader: ThetaStore::load() on a file the harness writes, for a controller with two
// rule bases of 3 and 2 rules under the fingerprint the seeds carry. load() never throws
// (bad_alloc aside): anything else escaping is a finding. Properties: either Θ of exactly the
// expected sizes, every value finite and >= 0, or a reason that starts with the file's path.
#include "ctracc/app/theta_store.hpp"

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const ctracc::app::ThetaStore store([] {
    ctracc::app::ThetaStoreOptions o;
    o.directory = ctracc::fuzz::scratch_directory();
    o.file_name = "theta.json";
    o.create_directory = false;
    return o;
  }());
  static const std::string path = store.path();
  static const std::vector<std::size_t> sizes = {3, 2};
  ctracc::fuzz::write_file(path, std::string_view(reinterpret_cast<const char*>(data), size));

  const ctracc::app::ThetaLoadResult r = store.load("fnv1a64:00000000c0ffee00", sizes);
  CTRACC_FUZZ_CHECK(!r.reason.empty());
  if (r) {
    CTRACC_FUZZ_CHECK(r.theta->size() == sizes.size());
    for (std::size_t b = 0; b < sizes.size(); ++b) {
      CTRACC_FUZZ_CHECK(static_cast<std::size_t>((*r.theta)[b].size()) == sizes[b]);
      for (const double v : (*r.theta)[b]) CTRACC_FUZZ_CHECK(std::isfinite(v) && v >= 0.0);
    }
  } else {
    CTRACC_FUZZ_CHECK(r.reason.starts_with(path + ": "));
    CTRACC_FUZZ_CHECK(r.reason.find('\n') == std::string::npos);
  }
  return 0;
}
