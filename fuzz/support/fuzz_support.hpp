#pragma once
// Helpers shared by the libFuzzer harnesses (docs/TESTING.md, "Fuzzing"): a failed property
// aborts (libFuzzer records the input as a crash), CAN frames are built from the input bytes,
// and file-based loaders read a scratch file the harness rewrites for every input.

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <string_view>

#include "ctracc/hal/can/frame.hpp"

namespace ctracc::fuzz {

/// A property of the code under test does not hold: print it and abort, so that libFuzzer keeps
/// the input as crash-<sha1> (an exception would be a different kind of finding).
[[noreturn]] inline void fail(const char* file, int line, const char* what) {
  std::fprintf(stderr, "fuzz property violated at %s:%d: %s\n", file, line, what);
  std::abort();
}

#define CTRACC_FUZZ_CHECK(cond) \
  ((cond) ? static_cast<void>(0) : ::ctracc::fuzz::fail(__FILE__, __LINE__, #cond))

/// Reads the input front to back; past the end every read returns zeros.
class ByteReader {
 public:
  ByteReader(const std::uint8_t* data, std::size_t size) noexcept : data_(data), size_(size) {}
  std::uint8_t u8() noexcept { return pos_ < size_ ? data_[pos_++] : 0; }
  // Little endian; one statement per read (the operands of | are unsequenced).
  std::uint16_t u16() noexcept {
    const unsigned lo = u8();
    const unsigned hi = u8();
    return static_cast<std::uint16_t>(lo | (hi << 8));
  }
  std::uint32_t u32() noexcept {
    const std::uint32_t lo = u16();
    const std::uint32_t hi = u16();
    return lo | (hi << 16);
  }
  double f64() noexcept {
    std::uint64_t bits = 0;
    for (unsigned i = 0; i < 8; ++i) bits |= std::uint64_t{u8()} << (8 * i);
    double d = 0.0;
    std::memcpy(&d, &bits, sizeof d);
    return d;
  }
  std::size_t remaining() const noexcept { return size_ - pos_; }
  const std::uint8_t* rest() const noexcept { return data_ + pos_; }
  void skip(std::size_t n) noexcept { pos_ += n < remaining() ? n : remaining(); }

 private:
  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t pos_ = 0;
};

/// One CAN frame from the input: flags (1 byte), len (1 byte, unchecked: 0..255), id (4 bytes
/// little endian, unmasked), then up to 64 data bytes. Nothing is normalised: a decoder must
/// itself refuse a frame that is not well formed (hal::can::is_well_formed), as a transport bug or
/// a MemoryTransport test could hand it one.
inline hal::can::CanFrame read_frame(ByteReader& in) noexcept {
  hal::can::CanFrame f;
  f.flags = in.u8();
  f.len = in.u8();
  f.id = in.u32();
  for (std::size_t i = 0; i < hal::can::kFdMaxLength && in.remaining() > 0; ++i)
    f.data[i] = in.u8();
  return f;
}

/// Equality of the identifier, the length, the `len` payload bytes and the format flags
/// (extended, remote, FD, error frame). BRS and ESI mean nothing without FD, and the codecs
/// (classic frames only) neither read nor set them.
inline bool same_frame(const hal::can::CanFrame& a, const hal::can::CanFrame& b) noexcept {
  constexpr std::uint8_t kFormat =
      hal::can::kExtendedId | hal::can::kRemote | hal::can::kFd | hal::can::kErrorFrame;
  if (a.id != b.id || a.len != b.len || (a.flags & kFormat) != (b.flags & kFormat)) return false;
  const std::size_t n = a.len < hal::can::kFdMaxLength ? a.len : hal::can::kFdMaxLength;
  return std::memcmp(a.data.data(), b.data.data(), n) == 0;
}

/// A private directory of this process, removed when the process exits normally: under
/// $CTRACC_FUZZ_SCRATCH when set (scripts/fuzz sets it and removes it afterwards, also after a
/// crash), else /dev/shm when writable, else $TMPDIR or /tmp.
inline const char* scratch_directory() {
  // A plain array, not a std::string: the atexit handler below may run after the destructors of
  // function-local statics.
  static char dir[4096] = {};
  if (dir[0] != '\0') return dir;
  std::string base;
  if (const char* s = std::getenv("CTRACC_FUZZ_SCRATCH"); s != nullptr && *s != '\0') {
    base = s;
  } else if (::access("/dev/shm", W_OK) == 0) {
    base = "/dev/shm";
  } else {
    const char* tmp = std::getenv("TMPDIR");
    base = tmp != nullptr && *tmp != '\0' ? tmp : "/tmp";
  }
  const std::string pattern = base + "/ctracc-fuzz-XXXXXX";
  if (pattern.size() >= sizeof dir) {
    std::fprintf(stderr, "ctracc fuzz: scratch path too long: %s\n", pattern.c_str());
    std::abort();
  }
  std::memcpy(dir, pattern.c_str(), pattern.size() + 1);
  if (::mkdtemp(dir) == nullptr) {
    std::perror("ctracc fuzz: mkdtemp");
    std::abort();
  }
  std::atexit([] {
    std::error_code ec;
    std::filesystem::remove_all(dir, ec);
  });
  return dir;
}

/// Replaces `path` with exactly `bytes` (aborts if it cannot: the harness, not the code under
/// test, failed).
inline void write_file(const std::filesystem::path& path, std::string_view bytes) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr || std::fwrite(bytes.data(), 1, bytes.size(), f) != bytes.size() ||
      std::fclose(f) != 0) {
    std::perror(path.c_str());
    std::abort();
  }
}

}  // namespace ctracc::fuzz
