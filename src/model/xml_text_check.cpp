#include "xml_text_check.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <vector>

#include "ctracc/model/urdf_loader.hpp"
#include "strict_number.hpp"

namespace ctracc::model::detail {
namespace {

bool is_xml_space(unsigned char c) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\n';
}

bool is_ascii_letter(unsigned char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z');
}

bool is_ascii_digit(unsigned char c) {
  return c >= '0' && c <= '9';
}

// TinyXML's element names: a first byte that is a letter, '_' or any byte from 127 up (its
// IsAlpha takes every non-ASCII byte for a letter), then also digits, '-', '.' and ':'.
bool is_name_start(unsigned char c) {
  return is_ascii_letter(c) || c == '_' || c >= 127;
}

bool is_name_char(unsigned char c) {
  return is_name_start(c) || is_ascii_digit(c) || c == '-' || c == '.' || c == ':';
}

// ASCII-only names for processing instructions and their attributes.
bool is_ascii_name_start(unsigned char c) {
  return is_ascii_letter(c) || c == '_';
}

bool is_ascii_name_char(unsigned char c) {
  return is_ascii_name_start(c) || is_ascii_digit(c) || c == '-' || c == '.' || c == ':';
}

class XmlTextChecker {
 public:
  XmlTextChecker(std::string_view text, const std::string& source) : text_(text), source_(source) {}

  void run() {
    if (text_.size() > kMaxUrdfBytes) {
      fail(fmt::format("is {} bytes, more than the {} bytes (16 MiB) a URDF may have", text_.size(),
                       kMaxUrdfBytes));
    }
    if (text_.empty()) fail("is empty");
    check_characters();
    check_markup();
  }

 private:
  [[noreturn]] void fail(const std::string& reason) const {
    throw UrdfError(fmt::format("{}: {}", source_, reason));
  }

  [[noreturn]] void fail_at(std::size_t offset, const std::string& reason) const {
    fail(fmt::format("line {}: {}", line_of(offset), reason));
  }

  std::size_t line_of(std::size_t offset) const {
    const auto end = text_.begin() + static_cast<std::ptrdiff_t>(std::min(offset, text_.size()));
    return 1 + static_cast<std::size_t>(std::count(text_.begin(), end, '\n'));
  }

  [[noreturn]] void fail_byte(std::size_t offset) const {
    fail(fmt::format("is not XML text (byte 0x{:02x} at offset {})",
                     static_cast<unsigned char>(text_[offset]), offset));
  }

  // XML 1.0 Char (section 2.2) in UTF-8: tab, LF, CR, U+0020-U+D7FF, U+E000-U+FFFD,
  // U+10000-U+10FFFF, each in its shortest encoding. Also what keeps TinyXML's multi-byte
  // stepping (it skips 2-4 bytes after a lead byte without looking) inside the text.
  void check_characters() const {
    const std::size_t n = text_.size();
    std::size_t i = 0;
    while (i < n) {
      const auto b = static_cast<unsigned char>(text_[i]);
      if (b < 0x80) {
        if (b < 0x20 && b != '\t' && b != '\n' && b != '\r') fail_byte(i);
        ++i;
        continue;
      }
      std::size_t length = 0;
      unsigned char second_min = 0x80;
      unsigned char second_max = 0xBF;
      if (b >= 0xC2 && b <= 0xDF) {
        length = 2;
      } else if (b >= 0xE0 && b <= 0xEF) {
        length = 3;
        if (b == 0xE0) second_min = 0xA0;  // overlong
        if (b == 0xED) second_max = 0x9F;  // UTF-16 surrogates
      } else if (b >= 0xF0 && b <= 0xF4) {
        length = 4;
        if (b == 0xF0) second_min = 0x90;  // overlong
        if (b == 0xF4) second_max = 0x8F;  // above U+10FFFF
      } else {
        fail_byte(i);
      }
      for (std::size_t k = 1; k < length; ++k) {
        if (i + k >= n) fail_byte(i);
        const auto c = static_cast<unsigned char>(text_[i + k]);
        const unsigned char lo = k == 1 ? second_min : 0x80;
        const unsigned char hi = k == 1 ? second_max : 0xBF;
        if (c < lo || c > hi) fail_byte(i + k);
      }
      // U+FFFE and U+FFFF are not XML characters.
      if (b == 0xEF && static_cast<unsigned char>(text_[i + 1]) == 0xBF &&
          static_cast<unsigned char>(text_[i + 2]) >= 0xBE) {
        fail_byte(i);
      }
      i += length;
    }
    // Only white space (after an optional byte-order mark): nothing an XML parser could read.
    std::size_t start = text_.starts_with("\xEF\xBB\xBF") ? 3 : 0;
    const bool blank = std::all_of(text_.begin() + static_cast<std::ptrdiff_t>(start), text_.end(),
                                   [](char c) { return is_xml_space(c); });
    if (blank) fail("is empty (white space only)");
  }

  bool at(std::size_t i, std::string_view token) const {
    return text_.substr(i, token.size()) == token;
  }

  // "<?name attribute="value" ...?>" with ASCII names and values free of white space, '<', '&'
  // and quotes, ending at its first '>'. Within that form TinyXML's two readings of "<?"
  // markup (an XML declaration whose version, encoding and standalone values it reads as
  // quoted strings, anything else up to the first '>') end where this check ends it.
  bool is_plain_processing_instruction(std::size_t begin, std::size_t gt) const {
    if (gt < begin + 3 || text_[gt - 1] != '?') return false;
    const std::string_view body = text_.substr(begin + 2, gt - 1 - (begin + 2));
    std::size_t p = 0;
    const auto name = [&]() {
      if (p >= body.size() || !is_ascii_name_start(static_cast<unsigned char>(body[p])))
        return false;
      while (p < body.size() && is_ascii_name_char(static_cast<unsigned char>(body[p]))) ++p;
      return true;
    };
    const auto spaces = [&]() {
      const std::size_t from = p;
      while (p < body.size() && is_xml_space(static_cast<unsigned char>(body[p]))) ++p;
      return p - from;
    };
    if (!name()) return false;
    for (;;) {
      const std::size_t gap = spaces();
      if (p == body.size()) return true;
      if (gap == 0 || !name()) return false;
      spaces();
      if (p == body.size() || body[p] != '=') return false;
      ++p;
      spaces();
      if (p == body.size() || (body[p] != '"' && body[p] != '\'')) return false;
      const char quote = body[p++];
      for (;;) {
        if (p == body.size()) return false;
        const auto c = static_cast<unsigned char>(body[p]);
        if (c == static_cast<unsigned char>(quote)) break;
        if (c >= 0x80 || is_xml_space(c) || c == '<' || c == '&' || c == '"' || c == '\'')
          return false;
        ++p;
      }
      ++p;  // the closing quote
    }
  }

  struct OpenElement {
    std::string_view name;
    std::size_t offset;
  };

  static std::string tag(std::string_view name) { return "<" + shortened_for_message(name) + ">"; }

  struct Counts {
    std::size_t elements = 0;
    std::size_t attributes = 0;
  };

  void check_markup() const {
    std::vector<OpenElement> open;
    open.reserve(kMaxXmlDepth + 1);
    Counts counts;
    const std::size_t n = text_.size();
    std::size_t i = 0;
    for (;;) {
      i = text_.find('<', i);  // everything up to it is character data
      if (i == std::string_view::npos) break;
      if (at(i, "<!--")) {
        const std::size_t end = text_.find("-->", i + 4);
        if (end == std::string_view::npos) fail_at(i, "comment '<!--' is not closed by '-->'");
        i = end + 3;
      } else if (at(i, "<![CDATA[")) {
        const std::size_t end = text_.find("]]>", i + 9);
        if (end == std::string_view::npos) fail_at(i, "CDATA section is not closed by ']]>'");
        i = end + 3;
      } else if (at(i, "<?")) {
        const std::size_t gt = text_.find('>', i + 2);
        if (gt == std::string_view::npos) fail_at(i, "'<?' is not closed by '?>'");
        if (!is_plain_processing_instruction(i, gt)) {
          fail_at(i,
                  "processing instruction is not of the form <?name attribute=\"value\" ...?> "
                  "(ASCII, no '>' inside, values without spaces)");
        }
        i = gt + 1;
      } else if (at(i, "<!")) {
        // <!DOCTYPE ...> and the like: TinyXML skips them up to the first '>', so does this.
        const std::size_t gt = text_.find('>', i + 2);
        if (gt == std::string_view::npos) fail_at(i, "'<!' is not closed by '>'");
        i = gt + 1;
      } else if (at(i, "</")) {
        const std::size_t gt = text_.find('>', i + 2);
        if (gt == std::string_view::npos) fail_at(i, "end tag is not closed by '>'");
        const std::string_view name = text_.substr(i + 2, gt - (i + 2));
        if (open.empty()) {
          fail_at(i, fmt::format("end tag '</{}' closes no element", tag(name).substr(1)));
        }
        // TinyXML accepts exactly "</name>", without white space before the '>'.
        if (name != open.back().name) {
          fail_at(i, fmt::format("end tag '</{}' does not close {} of line {}", tag(name).substr(1),
                                 tag(open.back().name), line_of(open.back().offset)));
        }
        open.pop_back();
        i = gt + 1;
      } else if (i + 1 < n && is_name_start(static_cast<unsigned char>(text_[i + 1]))) {
        i = start_tag(i, open, counts);
      } else {
        fail_at(i, "'<' is not followed by an element name, '/', '!' or '?'");
      }
    }
    if (!open.empty()) {
      fail_at(open.back().offset, fmt::format("element {} is not closed", tag(open.back().name)));
    }
  }

  // Returns the offset after the tag's '>'.
  std::size_t start_tag(std::size_t begin, std::vector<OpenElement>& open, Counts& counts) const {
    const std::size_t n = text_.size();
    std::size_t k = begin + 1;
    while (k < n && is_name_char(static_cast<unsigned char>(text_[k]))) ++k;
    const std::string_view name = text_.substr(begin + 1, k - (begin + 1));
    // TinyXML reads a quote only as the start of a value after '='; a quote anywhere else makes
    // it stop with an error. So in a tag it accepts, quotes pair up exactly as counted here.
    std::size_t attributes = 0;
    char quote = 0;
    std::size_t quote_offset = 0;
    for (;; ++k) {
      if (k == n) {
        if (quote != 0) {
          fail_at(quote_offset,
                  fmt::format("attribute value in {} is not closed by its quote", tag(name)));
        }
        fail_at(begin, fmt::format("start tag {} is not closed by '>'", tag(name)));
      }
      const char c = text_[k];
      if (quote != 0) {
        if (c == quote) quote = 0;
      } else if (c == '"' || c == '\'') {
        quote = c;
        quote_offset = k;
      } else if (c == '=') {
        if (++attributes > kMaxXmlAttributes) {
          fail_at(begin, fmt::format("element {} has more than {} attributes", tag(name),
                                     kMaxXmlAttributes));
        }
        if (++counts.attributes > kMaxXmlAttributesTotal) {
          fail_at(begin, fmt::format("more than {} XML attributes", kMaxXmlAttributesTotal));
        }
      } else if (c == '>') {
        break;
      }
    }
    if (++counts.elements > kMaxXmlElements) {
      fail_at(begin, fmt::format("more than {} XML elements", kMaxXmlElements));
    }
    const bool empty_element = text_[k - 1] == '/';
    if (!empty_element) {
      if (open.size() == kMaxXmlDepth) {
        fail_at(begin, fmt::format("XML nested deeper than {} elements", kMaxXmlDepth));
      }
      open.push_back({name, begin});
    }
    return k + 1;
  }

  std::string_view text_;
  const std::string& source_;
};

}  // namespace

void check_xml_text(std::string_view text, const std::string& source) {
  XmlTextChecker(text, source).run();
}

}  // namespace ctracc::model::detail
