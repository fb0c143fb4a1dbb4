#pragma once
// The client side of one CiA 301 SDO transfer (§7.2.4.3), expedited or segmented: which request
// goes out next, given the server's last answer, with the toggle bit, the announced size and
// the object checked on the way. Pure and allocation-free (a fixed buffer of
// kMaxSdoTransferBytes); the caller sends request() and feeds on_response() each answer, and
// keeps the time (on a timeout it sends timeout_abort()).

#include <array>
#include <cstddef>
#include <cstdint>

#include "ctracc/hal/protocol/sdo.hpp"

namespace ctracc::hal::protocol::canopen {

class SdoClientTransfer {
 public:
  enum class Step : std::uint8_t {
    kSend,    ///< request() is the next frame to send
    kDone,    ///< the transfer is complete: data() / value()
    kFailed,  ///< abort_code() says why; send request() when aborted_by_server() is false
  };

  /// Reads index:sub.
  void begin_upload(std::uint16_t index, std::uint8_t sub) noexcept;
  /// Writes `length` bytes (little endian for numbers): expedited up to 4 bytes unless
  /// `segmented`, else in segments of 7. false when length exceeds kMaxSdoTransferBytes.
  bool begin_download(std::uint16_t index, std::uint8_t sub, const std::uint8_t* bytes,
                      std::size_t length, bool segmented = false) noexcept;

  /// The request to send now (after begin_* or a kSend step, or the client's own abort after
  /// kFailed).
  const SdoMessage& request() const noexcept { return request_; }
  /// The server's answer to request().
  Step on_response(const SdoMessage& response) noexcept;
  /// The abort to send when the server does not answer in time (05040000h).
  SdoMessage timeout_abort() const noexcept;

  std::uint16_t index() const noexcept { return index_; }
  std::uint8_t subindex() const noexcept { return sub_; }
  bool upload() const noexcept { return upload_; }
  /// Whether the transfer moves its data in segments (known after the server's first answer
  /// for an upload).
  bool segmented() const noexcept { return segmented_; }
  std::uint32_t abort_code() const noexcept { return abort_code_; }
  bool aborted_by_server() const noexcept { return aborted_by_server_; }
  /// A short reason for a failure the client found ("toggle bit not alternated", ...); the
  /// server's abort code text otherwise.
  const char* failure() const noexcept { return failure_; }
  /// Uploaded bytes.
  const std::uint8_t* data() const noexcept { return buffer_.data(); }
  std::size_t size() const noexcept { return size_; }
  /// The first up to 4 uploaded bytes as a little-endian number.
  std::uint32_t value() const noexcept;

 private:
  Step fail(std::uint32_t code, const char* why) noexcept;
  Step next_download_segment() noexcept;

  SdoMessage request_;
  std::uint16_t index_ = 0;
  std::uint8_t sub_ = 0;
  bool upload_ = true, segmented_ = false, initiated_ = false, toggle_ = false;
  bool size_known_ = false;
  std::size_t expected_ = 0;  // upload: the announced size (when known)
  std::size_t sent_ = 0;      // download: bytes sent in segments so far
  std::array<std::uint8_t, kMaxSdoTransferBytes> buffer_{};
  std::size_t size_ = 0;
  std::uint32_t abort_code_ = 0;
  bool aborted_by_server_ = false;
  const char* failure_ = "";
};

}  // namespace ctracc::hal::protocol::canopen
