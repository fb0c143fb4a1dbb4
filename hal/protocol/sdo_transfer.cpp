#include "ctracc/hal/protocol/sdo_transfer.hpp"

namespace ctracc::hal::protocol::canopen {

void SdoClientTransfer::begin_upload(std::uint16_t index, std::uint8_t sub) noexcept {
  *this = {};
  index_ = index;
  sub_ = sub;
  upload_ = true;
  request_ = sdo_upload(index, sub);
}

bool SdoClientTransfer::begin_download(std::uint16_t index, std::uint8_t sub,
                                       const std::uint8_t* bytes, std::size_t length,
                                       bool segmented) noexcept {
  *this = {};
  index_ = index;
  sub_ = sub;
  upload_ = false;
  if (length > buffer_.size() || (length > 0 && bytes == nullptr)) return false;
  for (std::size_t i = 0; i < length; ++i) buffer_[i] = bytes[i];
  size_ = length;
  segmented_ = segmented || length > 4 || length == 0;
  if (segmented_) {
    request_ = sdo_segmented_download(index, sub, static_cast<std::uint32_t>(length));
  } else {
    std::uint32_t v = 0;
    for (std::size_t i = 0; i < length; ++i) v |= std::uint32_t{bytes[i]} << (8 * i);
    request_ = sdo_download(index, sub, v, static_cast<std::uint8_t>(length));
  }
  return true;
}

SdoMessage SdoClientTransfer::timeout_abort() const noexcept {
  return sdo_abort(index_, sub_, kAbortTimeout);
}

std::uint32_t SdoClientTransfer::value() const noexcept {
  std::uint32_t v = 0;
  for (std::size_t i = 0; i < size_ && i < 4; ++i) v |= std::uint32_t{buffer_[i]} << (8 * i);
  return v;
}

SdoClientTransfer::Step SdoClientTransfer::fail(std::uint32_t code, const char* why) noexcept {
  abort_code_ = code;
  failure_ = why;
  request_ = sdo_abort(index_, sub_, code);
  return Step::kFailed;
}

SdoClientTransfer::Step SdoClientTransfer::next_download_segment() noexcept {
  const std::size_t n = size_ - sent_ < 7 ? size_ - sent_ : 7;
  request_ = sdo_segment(SdoCommand::kDownloadSegmentRequest, toggle_, buffer_.data() + sent_, n,
                         sent_ + n == size_);
  sent_ += n;
  return Step::kSend;
}

SdoClientTransfer::Step SdoClientTransfer::on_response(const SdoMessage& r) noexcept {
  if (r.command == SdoCommand::kAbort) {
    // A segment's abort names the object too (CiA 301 §7.2.4.3.17); either way it ends here.
    abort_code_ = r.value;
    aborted_by_server_ = true;
    failure_ = abort_code_text(r.value);
    return Step::kFailed;
  }
  if (!initiated_) {
    const bool expected = upload_ ? r.command == SdoCommand::kUploadResponse
                                  : r.command == SdoCommand::kDownloadResponse;
    if (!expected) return fail(kAbortCommandSpecifier, "unexpected SDO answer");
    if (r.index != index_ || r.subindex != sub_) {
      return fail(kAbortGeneral, "the answer names another object");
    }
    initiated_ = true;
    if (upload_) {
      if (!r.segmented) {
        // Expedited: up to 4 bytes in the answer (all 4 when the size is not indicated).
        size_ = r.size == 0 ? 4 : r.size;
        for (std::size_t i = 0; i < size_; ++i)
          buffer_[i] = static_cast<std::uint8_t>(r.value >> (8 * i));
        return Step::kDone;
      }
      segmented_ = true;
      size_known_ = r.size_indicated;
      expected_ = r.value;
      if (size_known_ && expected_ > buffer_.size()) {
        return fail(kAbortOutOfMemory, "the object is larger than the transfer buffer");
      }
      request_ = sdo_segment(SdoCommand::kUploadSegmentRequest, toggle_);
      return Step::kSend;
    }
    if (!segmented_) return Step::kDone;
    return next_download_segment();
  }
  // A segment's answer: the same toggle bit as the request it answers.
  const bool expected = upload_ ? r.command == SdoCommand::kUploadSegmentResponse
                                : r.command == SdoCommand::kDownloadSegmentResponse;
  if (!expected) return fail(kAbortCommandSpecifier, "unexpected SDO answer");
  if (r.toggle != toggle_) return fail(kAbortToggleBit, "toggle bit not alternated");
  toggle_ = !toggle_;
  if (upload_) {
    if (size_ + r.length > buffer_.size()) {
      return fail(kAbortOutOfMemory, "the object is larger than the transfer buffer");
    }
    if (size_known_ && size_ + r.length > expected_) {
      return fail(kAbortLengthMismatch, "more data than the announced size");
    }
    for (std::size_t i = 0; i < r.length; ++i) buffer_[size_ + i] = r.data[i];
    size_ += r.length;
    if (!r.last) {
      request_ = sdo_segment(SdoCommand::kUploadSegmentRequest, toggle_);
      return Step::kSend;
    }
    if (size_known_ && size_ != expected_) {
      return fail(kAbortLengthMismatch, "less data than the announced size");
    }
    return Step::kDone;
  }
  if (sent_ == size_) return Step::kDone;
  return next_download_segment();
}

}  // namespace ctracc::hal::protocol::canopen
