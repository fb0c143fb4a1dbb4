// The nesting depth of a YAML text, found without recursion. The scan follows the token rules of
// yaml-cpp's scanner (YAML 1.2, chapter 6-8: indentation, indicators, scalars), so that it
// counts a level wherever yaml-cpp's recursive parser would descend one:
//   - a block sequence or mapping starts where a `- ` entry, a `? ` key or a simple key
//     followed by `: ` stands further right than the enclosing one (or, for a sequence, at the
//     column of an enclosing mapping: `key:\n- a`), and ends when a token stands left of it;
//   - `[` and `{` open a flow collection (outside scalars), `]` and `}` close it; a `key: value`
//     entry of a flow sequence is a mapping of its own;
//   - quoted scalars ('...' with '', "..." with \ escapes), block scalars (| >, by their
//     indentation), plain scalars (up to `: `, ` #`, a flow indicator in flow context, or a
//     less indented line) and comments are skipped, so brackets inside them do not count.

#include "yaml_text_limits.hpp"

#include <fmt/format.h>

#include <cstring>
#include <vector>

#include "ctracc/config/config_error.hpp"

namespace ctracc::config::detail {
namespace {

class NestingScan {
 public:
  NestingScan(std::string_view text, const std::string& file, int limit)
      : text_(text), file_(file), limit_(limit) {}

  int run() {
    while (true) {
      skip_to_next_token();
      if (at_end()) break;
      if (flows_.empty()) pop_indents_to_here();
      const char c = peek();
      if (column() == 0 && c == '%') {  // directive
        skip_to_break();
        indents_.clear();
        continue;
      }
      if (column() == 0 && (matches("---") || matches("...")) && blank_break_or_end(3)) {
        indents_.clear();
        key_column_ = -1;
        simple_key_allowed_ = false;
        pos_ += 3;
        continue;
      }
      if (c == '[' || c == '{') {
        // A flow collection where a simple key may start can be the key of a block mapping
        // that only its `: ` after the closing bracket reveals (`[a]: b`): count that mapping
        // while the collection is open.
        if (flows_.empty()) flow_key_level_ = simple_key_allowed_ ? 1 : 0;
        insert_potential_key();
        flows_.push_back(c == '[' ? kSequence : kMapping);
        check();
        node_expected_ = false;
        simple_key_allowed_ = true;
        can_be_json_ = false;
        ++pos_;
        continue;
      }
      if (c == ']' || c == '}') {
        close_flow_entry();
        if (!flows_.empty()) flows_.pop_back();
        node_expected_ = false;
        if (flows_.empty()) flow_key_level_ = 0;
        simple_key_allowed_ = false;
        can_be_json_ = true;
        ++pos_;
        continue;
      }
      if (c == ',') {
        close_flow_entry();
        node_expected_ = false;
        simple_key_allowed_ = true;
        can_be_json_ = false;
        ++pos_;
        continue;
      }
      if (c == '-' && flows_.empty() && blank_break_or_end(1)) {  // block entry
        push_indent(column(), true);
        node_expected_ = true;
        simple_key_allowed_ = true;
        can_be_json_ = false;
        ++pos_;
        continue;
      }
      if (c == '?' && blank_break_or_end(1)) {  // explicit key
        if (flows_.empty()) push_indent(column(), false);
        open_pair_in_flow_sequence();
        node_expected_ = true;
        simple_key_allowed_ = flows_.empty();
        ++pos_;
        continue;
      }
      if (c == ':' && value_here()) {
        // A `: ` where a node is expected (right after another `: ` or a `? `) is a mapping
        // with an empty key of its own in yaml-cpp (`a: : : 1` nests three deep), at any
        // column.
        const bool keyless = node_expected_;
        if (!flows_.empty()) {
          if (flows_.back() == kSequence)
            open_pair_in_flow_sequence();
          else if (keyless)
            push_flow(kKeyless);
        }
        if (key_column_ >= 0 && key_line_ == line_) {
          if (flows_.empty()) push_indent(key_column_, false);
          simple_key_allowed_ = false;
        } else {
          if (flows_.empty() && !push_indent(column(), false) && keyless) {
            indents_.push_back({column(), false});
            check();
          }
          simple_key_allowed_ = flows_.empty();
        }
        node_expected_ = true;
        key_column_ = -1;
        can_be_json_ = false;
        ++pos_;
        continue;
      }
      if (c == '&' || c == '*') {  // anchor, alias: a name up to a blank or flow indicator
        insert_potential_key();
        simple_key_allowed_ = false;
        can_be_json_ = false;
        ++pos_;
        while (!at_end() && !is_blank_or_break(peek()) && !one_of(peek(), "[]{},")) ++pos_;
        continue;
      }
      if (c == '!') {
        insert_potential_key();
        simple_key_allowed_ = false;
        can_be_json_ = false;
        skip_tag();
        continue;
      }
      if (flows_.empty() && (c == '|' || c == '>')) {
        skip_block_scalar();
        node_expected_ = false;
        simple_key_allowed_ = true;
        can_be_json_ = false;
        continue;
      }
      if (c == '\'' || c == '"') {
        insert_potential_key();
        skip_quoted(c);
        node_expected_ = false;
        simple_key_allowed_ = false;
        can_be_json_ = true;
        continue;
      }
      insert_potential_key();
      const bool ended_by_line = skip_plain();
      node_expected_ = false;
      simple_key_allowed_ = ended_by_line;
      can_be_json_ = false;
    }
    return max_depth_;
  }

 private:
  struct Indent {
    int column;
    bool sequence;
  };

  bool at_end() const { return pos_ >= text_.size(); }
  char peek(std::size_t ahead = 0) const {
    return pos_ + ahead < text_.size() ? text_[pos_ + ahead] : '\0';
  }
  bool matches(const char* s) const { return text_.substr(pos_, std::strlen(s)) == s; }
  static bool is_blank(char c) { return c == ' ' || c == '\t'; }
  static bool one_of(char c, const char* set) {
    return c != '\0' && std::strchr(set, c) != nullptr;
  }
  static bool is_blank_or_break(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; }
  bool blank_break_or_end(std::size_t ahead) const {
    return pos_ + ahead >= text_.size() || is_blank_or_break(text_[pos_ + ahead]);
  }
  bool break_here() const { return peek() == '\n' || (peek() == '\r' && peek(1) == '\n'); }
  int column() const { return static_cast<int>(pos_ - line_start_); }

  void eat_break() {
    pos_ += peek() == '\r' ? 2 : 1;
    ++line_;
    line_start_ = pos_;
  }
  void skip_to_break() {
    while (!at_end() && !break_here()) ++pos_;
  }

  void push_flow(char kind) {
    flows_.push_back(kind);
    check();
  }

  // A `key: value` entry of a flow sequence is a single-pair mapping (YAML 1.2, 7.4.1): one level
  // more, until the entry ends.
  void open_pair_in_flow_sequence() {
    if (!flows_.empty() && flows_.back() == kSequence) push_flow(kPair);
  }

  // `,` or a closing bracket ends the entry: its pair and keyless mappings end with it.
  void close_flow_entry() {
    while (!flows_.empty() && (flows_.back() == kPair || flows_.back() == kKeyless))
      flows_.pop_back();
  }

  void check() {
    const int depth = static_cast<int>(indents_.size() + flows_.size()) + flow_key_level_;
    if (depth > max_depth_) max_depth_ = depth;
    if (limit_ > 0 && depth > limit_) {
      throw ConfigError(file_, fmt::format("line {}", line_),
                        fmt::format("nested deeper than {} levels", limit_));
    }
  }

  // Returns whether a level was opened.
  bool push_indent(int column, bool sequence) {
    if (!indents_.empty()) {
      const Indent& top = indents_.back();
      if (column < top.column) return false;
      if (column == top.column && !(sequence && !top.sequence)) return false;
    }
    indents_.push_back({column, sequence});
    check();
    return true;
  }

  void pop_indents_to_here() {
    const int col = column();
    const bool block_entry = peek() == '-' && blank_break_or_end(1);
    while (!indents_.empty()) {
      const Indent& top = indents_.back();
      if (top.column < col) break;
      if (top.column == col && !(top.sequence && !block_entry)) break;
      indents_.pop_back();
    }
  }

  int top_indent() const { return indents_.empty() ? -1 : indents_.back().column; }

  void insert_potential_key() {
    if (simple_key_allowed_ && flows_.empty() && (key_column_ < 0 || key_line_ != line_)) {
      key_column_ = column();
      key_line_ = line_;
    }
  }

  bool value_here() const {
    if (flows_.empty()) return blank_break_or_end(1);
    if (can_be_json_) return true;
    return blank_break_or_end(1) || one_of(peek(1), ",]}");
  }

  void skip_to_next_token() {
    while (!at_end()) {
      while (!at_end() && is_blank(peek())) ++pos_;
      if (peek() == '#') skip_to_break();
      if (!break_here()) return;
      eat_break();
      key_column_ = -1;
      if (flows_.empty()) simple_key_allowed_ = true;
    }
  }

  // A tag: !<verbatim> (URI characters up to >), or ! followed by word characters and then
  // tag characters, with one more ! after a word-only handle (!handle!suffix). The tag
  // characters exclude [ ] , (YAML 1.2, 6.8.1), so `!a[` is a tag and a flow sequence.
  static bool is_word(char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '-';
  }
  static bool is_tag_char(char c) { return is_word(c) || one_of(c, "#;/?:@&=+$_.~*'()%"); }
  void skip_tag() {
    ++pos_;
    if (peek() == '<') {
      while (!at_end() && peek() != '>' && !is_blank_or_break(peek())) ++pos_;
      if (peek() == '>') ++pos_;
      return;
    }
    bool handle = true;
    while (!at_end()) {
      const char c = peek();
      if (c == '!' && handle) {
        ++pos_;
        while (!at_end() && is_tag_char(peek())) ++pos_;
        return;
      }
      if (is_word(c)) {
        ++pos_;
      } else if (is_tag_char(c)) {
        handle = false;
        ++pos_;
      } else {
        return;
      }
    }
  }

  void skip_quoted(char quote) {
    ++pos_;
    while (!at_end()) {
      if (break_here()) {
        eat_break();
        continue;
      }
      const char c = peek();
      if (quote == '\'' && c == '\'') {
        if (peek(1) == '\'') {
          pos_ += 2;
          continue;
        }
        ++pos_;
        return;
      }
      if (quote == '"' && c == '\\') {
        ++pos_;
        if (break_here())
          eat_break();
        else if (!at_end())
          ++pos_;
        continue;
      }
      if (quote == '"' && c == '"') {
        ++pos_;
        return;
      }
      ++pos_;
    }
  }

  // | or > with optional chomping and indentation indicators; content by indentation.
  void skip_block_scalar() {
    ++pos_;
    int indent = 1;
    bool detect = true;
    while (!at_end() && (peek() == '+' || peek() == '-' || (peek() >= '1' && peek() <= '9'))) {
      if (peek() >= '1' && peek() <= '9') {
        indent = peek() - '0';
        detect = false;
      }
      ++pos_;
    }
    skip_to_break();
    if (top_indent() >= 0) indent += top_indent();
    bool found_content = false;
    while (!at_end()) {
      // At a line break: look at the next line.
      eat_break();
      std::size_t p = pos_;
      while (p < text_.size() && text_[p] == ' ') ++p;
      const int spaces = static_cast<int>(p - pos_);
      const bool empty_line = p >= text_.size() || text_[p] == '\n' ||
                              (text_[p] == '\r' && p + 1 < text_.size() && text_[p + 1] == '\n');
      if (detect && !found_content && !empty_line) {
        indent = std::max(indent, spaces);
        found_content = true;
      }
      if (!empty_line && spaces < indent) return;  // this line is not the scalar's
      pos_ = p;
      skip_to_break();
    }
  }

  bool plain_end_here() const {
    const char c = peek();
    if (is_blank(c) && peek(1) == '#') return true;
    if (c == ':') {
      if (blank_break_or_end(1)) return true;
      if (!flows_.empty() && one_of(peek(1), ",]}")) return true;
    }
    return !flows_.empty() && one_of(c, ",?[]{}");
  }

  bool doc_indicator_here() const {
    return column() == 0 && (matches("---") || matches("...")) && blank_break_or_end(3);
  }

  // Returns whether the scalar ended because a line was less indented (a simple key may follow).
  bool skip_plain() {
    const int min_indent = !flows_.empty() ? 0 : top_indent() + 1;
    const int start_line = line_;
    ++pos_;  // the first character is the scalar's (the token rules above did not match it)
    bool ended_by_line = false;
    while (!at_end()) {
      while (!at_end() && !break_here() && !plain_end_here()) {
        if (doc_indicator_here()) return false;
        ++pos_;
      }
      if (at_end() || !break_here()) break;
      eat_break();
      while (peek() == ' ' && column() < min_indent && !plain_end_here()) ++pos_;
      while (is_blank(peek()) && !plain_end_here()) ++pos_;
      if (break_here() || at_end()) continue;  // an empty line
      if (column() < min_indent || doc_indicator_here()) {
        ended_by_line = true;
        break;
      }
    }
    if (line_ != start_line) key_column_ = -1;  // a simple key is one line
    return ended_by_line;
  }

  std::string_view text_;
  const std::string& file_;
  int limit_;
  std::size_t pos_ = 0;
  std::size_t line_start_ = 0;
  int line_ = 1;
  std::vector<Indent> indents_;
  static constexpr char kSequence = 'S';
  static constexpr char kMapping = 'M';
  static constexpr char kPair = 'P';
  static constexpr char kKeyless = 'K';
  std::vector<char> flows_;  // the open flow collections, innermost last
  int flow_key_level_ = 0;
  bool node_expected_ = false;  // the last token was `: `, `? ` or `- `
  bool simple_key_allowed_ = true;
  bool can_be_json_ = false;
  int key_column_ = -1;
  int key_line_ = 0;
  int max_depth_ = 0;
};

}  // namespace

void check_nesting_depth(std::string_view text, const std::string& file) {
  NestingScan(text, file, kMaxNestingDepth).run();
}

int nesting_depth(std::string_view text) {
  return NestingScan(text, std::string(), 0).run();
}

}  // namespace ctracc::config::detail
