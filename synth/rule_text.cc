#include "synth/rule_text.h"

#include <cctype>
#include <string>

namespace flotilla::synth {

namespace {

class Reader {
 public:
  Reader(std::string_view s, int connectors) : s_(s), n_(connectors) {}

  bool Label(RelLabel& out) {
    if (n_ == 0) {
      uint32_t a;
      if (!Number(a)) return false;
      out = {a, 0};
      return true;
    }
    uint32_t a, h;
    if (!Char('(') || !Number(a) || !Char(',') || !Number(h) || !Char(')')) return false;
    out = {a, static_cast<uint16_t>(h)};
    return true;
  }
  // A separator between two labels: ' ' (apart) or '-' (bonded).
  bool Separator(char& out) {
    const size_t start = i_;
    SkipSpaces();
    if (i_ < s_.size() && s_[i_] == '-' && !(i_ + 1 < s_.size() && s_[i_ + 1] == '>')) {
      ++i_;
      SkipSpaces();
      out = '-';
      return true;
    }
    out = ' ';
    return i_ > start;
  }
  bool Arrow() {
    SkipSpaces();
    if (s_.substr(i_, 2) != "->") return false;
    i_ += 2;
    SkipSpaces();
    return true;
  }
  bool AtEnd() {
    SkipSpaces();
    return i_ == s_.size();
  }
  size_t pos() const { return i_; }

 private:
  void SkipSpaces() {
    while (i_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[i_]))) ++i_;
  }
  bool Char(char c) {
    SkipSpaces();
    if (i_ >= s_.size() || s_[i_] != c) return false;
    ++i_;
    return true;
  }
  bool Number(uint32_t& out) {
    SkipSpaces();
    const size_t start = i_;
    uint64_t v = 0;
    while (i_ < s_.size() && std::isdigit(static_cast<unsigned char>(s_[i_]))) {
      v = v * 10 + static_cast<uint64_t>(s_[i_] - '0');
      if (v > 0xffffffffu) return false;
      ++i_;
    }
    out = static_cast<uint32_t>(v);
    return i_ > start;
  }

  std::string_view s_;
  int n_;
  size_t i_ = 0;
};

}  // namespace

StatusOr<Rule> ParsePaperRule(std::string_view text, int connectors, bool reverse) {
  Reader r(text, connectors);
  Rule rule;
  char left, right;
  auto fail = [&](const char* what) {
    return Status::InvalidArgument("rule \"" + std::string(text) + "\", column " +
                                   std::to_string(r.pos() + 1) + ": expected " + what);
  };
  if (!r.Label(rule.lhs[0])) return fail("a label");
  if (!r.Separator(left)) return fail("' ' or '-' between labels");
  if (!r.Label(rule.lhs[1])) return fail("a label");
  if (!r.Arrow()) return fail("'->'");
  if (!r.Label(rule.rhs[0])) return fail("a label");
  if (!r.Separator(right)) return fail("' ' or '-' between labels");
  if (!r.Label(rule.rhs[1])) return fail("a label");
  if (!r.AtEnd()) return fail("the end of the rule");
  if (left == ' ' && right == '-') {
    rule.kind = RuleKind::kLink;
  } else if (left == '-' && right == '-') {
    rule.kind = RuleKind::kUpdate;
  } else if (left == '-' && right == ' ') {
    rule.kind = RuleKind::kUnlink;
  } else {
    return Status::InvalidArgument("rule \"" + std::string(text) +
                                   "\": two apart modules cannot stay apart (\"a b -> c d\")");
  }
  rule.reverse = reverse && rule.kind == RuleKind::kUpdate;
  return rule;
}

}  // namespace flotilla::synth
