// The YAML configuration loader, as ctraccd --check-config runs it: load_config_file() on a file
// the harness writes (beside links to the repository's config/urdf, so that the robot.urdf and
// hal.sim.urdf paths of the seeds resolve: "urdf/..", "../urdf/.." and "../../../config/urdf/.."
// all do), then validate_controller() on what it accepts. config::ConfigError is the documented
// refusal ("FILE: key.path: reason"); any other exception escapes and libFuzzer reports it as a
// crash (uncaught exception -> abort), as does every sanitizer report.
#include "ctracc/config/config.hpp"

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

#include "ctracc/config/config_error.hpp"
#include "fuzz_support.hpp"

namespace {

std::filesystem::path config_path() {
  namespace fs = std::filesystem;
  const fs::path root = ctracc::fuzz::scratch_directory();
  const fs::path dir = root / "w" / "x" / "y";
  const fs::path urdf = fs::path(CTRACC_SOURCE_DIR) / "config" / "urdf";
  fs::create_directories(dir);
  fs::create_directories(root / "config");
  fs::create_directory_symlink(urdf, dir / "urdf");               // urdf/...
  fs::create_directory_symlink(urdf, root / "w" / "x" / "urdf");  // ../urdf/...
  fs::create_directory_symlink(urdf, root / "config" / "urdf");   // ../../../config/urdf/...
  return dir / "fuzz.yaml";
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::filesystem::path path = config_path();
  ctracc::fuzz::write_file(path, std::string_view(reinterpret_cast<const char*>(data), size));
  try {
    const ctracc::config::Config config = ctracc::config::load_config_file(path.string());
    CTRACC_FUZZ_CHECK(config.dof() >= 1);
    ctracc::config::validate_controller(config);
  } catch (const ctracc::config::ConfigError& e) {
    // The message names the file first (docs/CONFIG.md).
    CTRACC_FUZZ_CHECK(std::string_view(e.what()).starts_with(path.string()) ||
                      std::string_view(e.what()).starts_with(path.filename().string()));
  }
  return 0;
}
