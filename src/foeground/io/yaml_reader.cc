#include "foeground/io/yaml_reader.h"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <limits>
#include <system_error>
#include <unordered_set>
#include <utility>

namespace foeground::yaml {
namespace {

using Kind = Node::Kind;

constexpr char kTabMessage[] = "tab character (YAML indents and separates with spaces)";

bool IsDigit(char c) { return c >= '0' && c <= '9'; }

bool AllDigits(std::string_view s) {
  if (s.empty()) return false;
  for (char c : s) {
    if (!IsDigit(c)) return false;
  }
  return true;
}

// digits [ '.' digits ] [ e|E [+-] digits ], with a digit in the mantissa and a '.' or an
// exponent (else it is an integer or a word): "1.", ".5", "1e5", "1.5E-3".
bool IsDecimal(std::string_view s) {
  size_t i = 0;
  size_t mantissa_digits = 0;
  while (i < s.size() && IsDigit(s[i])) ++i, ++mantissa_digits;
  bool fraction = false;
  if (i < s.size() && s[i] == '.') {
    fraction = true;
    ++i;
    while (i < s.size() && IsDigit(s[i])) ++i, ++mantissa_digits;
  }
  if (mantissa_digits == 0) return false;
  bool exponent = false;
  if (i < s.size() && (s[i] == 'e' || s[i] == 'E')) {
    ++i;
    if (i < s.size() && (s[i] == '+' || s[i] == '-')) ++i;
    if (!AllDigits(s.substr(i))) return false;
    exponent = true;
    i = s.size();
  }
  return i == s.size() && (fraction || exponent);
}

// The characters that end a plain word inside [ ] or { }.
bool IsFlowStop(char c) {
  return c == ' ' || c == ',' || c == '[' || c == ']' || c == '{' || c == '}' || c == '\n' ||
         c == '\r' || c == '\t' || c == '\0';
}

bool IsBlankOrEnd(char c) { return c == ' ' || c == '\n' || c == '\r' || c == '\0'; }

bool IsTagChar(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || IsDigit(c) || c == '-' || c == '_' ||
         c == '.' || c == ':' || c == '/';
}

// OpenCV reads .inf / .nan in any case, and writes ".Nan" and "-.Inf".
bool EqualsIgnoringCase(std::string_view s, std::string_view lower) {
  if (s.size() != lower.size()) return false;
  for (size_t i = 0; i < s.size(); ++i) {
    const char c = s[i] >= 'A' && s[i] <= 'Z' ? static_cast<char>(s[i] - 'A' + 'a') : s[i];
    if (c != lower[i]) return false;
  }
  return true;
}

std::string_view TrimRight(std::string_view s) {
  while (!s.empty() && s.back() == ' ') s.remove_suffix(1);
  return s;
}

// One pass over the text with a cursor; every function consumes what it reads, so the whole
// parse is linear in the text's length. Recursion goes one level per nested collection and
// stops at kMaxDepth.
class Parser {
 public:
  explicit Parser(std::string_view text) : s_(text) {}

  Node ParseDocument() {
    CheckCharacters();
    if (s_.substr(0, 3) == "\xEF\xBB\xBF") pos_ = line_start_ = 3;  // UTF-8 byte-order mark
    bool directive = false;
    bool started = false;
    for (;;) {
      SkipToContent();
      if (AtEnd()) return EmptyMap();
      if (Column() == 0 && Peek() == '%') {
        if (directive || started) Fail("a directive must come first, and only once");
        ParseDirective();
        directive = true;
      } else if (AtMarker("---")) {
        if (started) Fail("a second '---': a calibration file holds one YAML document");
        pos_ += 3;
        EndLine("unexpected text after '---'");
        started = true;
      } else {
        break;
      }
    }
    Node root = EmptyMap();
    if (!AtMarker("...")) {
      const int indent = Column();
      if (AtSeqItem()) Fail("the top level must be key: value pairs, not a sequence");
      if (Peek() == '[' || Peek() == '{') {
        root = ParseFlow(-1, 1);
        EndLine("unexpected text after the value");
        SkipToContent();
        if (root.kind != Kind::kMap) {
          line_ = root.line;
          Fail("the top level must be key: value pairs, not a sequence");
        }
      } else {
        root = ParseBlockMap(1);
      }
      if (!AtEnd() && !AtMarker("---") && !AtMarker("...")) {
        Fail(Column() < indent ? "this line is indented less than the top-level keys"
                               : "unexpected indentation");
      }
    }
    if (AtMarker("---")) Fail("a second '---': a calibration file holds one YAML document");
    if (AtMarker("...")) {
      pos_ += 3;
      EndLine("unexpected text after '...'");
      SkipToContent();
      if (!AtEnd()) Fail("text after the end of the document ('...')");
    }
    return root;
  }

 private:
  // Where a value starts decides what may follow it on its line.
  enum class Context { kMapValue, kSeqItem };

  [[noreturn]] void Fail(const std::string& message) const { throw ParseError(line_, message); }

  // '\0' past the end: NUL bytes are refused up front, so it can only mean "end".
  char Peek(size_t ahead = 0) const { return pos_ + ahead < s_.size() ? s_[pos_ + ahead] : '\0'; }
  bool AtEnd() const { return pos_ >= s_.size(); }
  int Column() const { return static_cast<int>(pos_ - line_start_); }
  // A lone '\r' is refused up front, so '\r' is always the start of "\r\n".
  bool AtNewline() const { return Peek() == '\n' || Peek() == '\r'; }
  bool AtComment() const { return Peek() == '#' && (pos_ == line_start_ || s_[pos_ - 1] == ' '); }
  bool AtLineEnd() const { return AtEnd() || AtNewline() || AtComment(); }
  bool AtSeqItem() const { return Peek() == '-' && IsBlankOrEnd(Peek(1)); }
  bool AtMarker(std::string_view marker) const {
    return Column() == 0 && s_.substr(pos_, 3) == marker && IsBlankOrEnd(Peek(3));
  }

  Node EmptyMap() const {
    Node n;
    n.kind = Kind::kMap;
    return n;
  }

  void CheckDepth(int depth) const {
    if (depth > kMaxDepth) {
      Fail("nesting deeper than " + std::to_string(kMaxDepth) + " levels");
    }
  }

  // Control characters are refused before parsing, so the parser only ever meets printable
  // text, spaces, tabs and line ends.
  void CheckCharacters() {
    for (size_t i = 0; i < s_.size(); ++i) {
      const auto c = static_cast<unsigned char>(s_[i]);
      if (c == '\n') {
        ++line_;
      } else if (c == '\r') {
        if (i + 1 >= s_.size() || s_[i + 1] != '\n') Fail("carriage return without a line feed");
      } else if (c == 0) {
        Fail("NUL byte in a text file");
      } else if ((c < 0x20 && c != '\t') || c == 0x7f) {
        char hex[8];
        std::snprintf(hex, sizeof(hex), "0x%02x", c);
        Fail(std::string("control character ") + hex);
      }
    }
    line_ = 1;
  }

  void SkipSpaces() {
    while (Peek() == ' ') ++pos_;
    if (Peek() == '\t') Fail(kTabMessage);
  }

  void SkipComment() {
    while (!AtEnd() && !AtNewline()) ++pos_;
  }

  void ConsumeNewline() {
    pos_ += Peek() == '\r' ? 2 : 1;
    ++line_;
    line_start_ = pos_;
  }

  // The rest of the line must be spaces and an optional comment; moves to the next line.
  void EndLine(const char* message) {
    SkipSpaces();
    if (AtComment()) SkipComment();
    if (AtNewline()) {
      ConsumeNewline();
    } else if (!AtEnd()) {
      Fail(message);
    }
  }

  // From the start of a line: skips blank and comment-only lines, stopping at the first
  // character of a content line (its column is the line's indent) or at the end.
  void SkipToContent() {
    for (;;) {
      SkipSpaces();
      if (AtComment()) SkipComment();
      if (!AtNewline()) return;
      ConsumeNewline();
    }
  }

  void ParseDirective() {
    if (s_.substr(pos_, 5) != "%YAML") Fail("unsupported directive (only %YAML:1.x)");
    pos_ += 5;
    if (Peek() == ':') {
      ++pos_;
    } else {
      if (Peek() != ' ') Fail("unsupported %YAML directive (expected %YAML:1.x)");
      SkipSpaces();
    }
    if (Peek() != '1' || Peek(1) != '.' || !IsDigit(Peek(2))) {
      Fail("unsupported %YAML directive (expected %YAML:1.x)");
    }
    pos_ += 2;
    while (IsDigit(Peek())) ++pos_;
    EndLine("unsupported %YAML directive (expected %YAML:1.x)");
  }

  // Position of the ':' (followed by a space or the line end) that ends a key on this line, or
  // npos. `colon_seen` tells a "key:value" typo apart from a line without any ':'.
  size_t KeyEnd(bool* colon_seen = nullptr) const {
    for (size_t i = pos_; i < s_.size() && s_[i] != '\n' && s_[i] != '\r' && s_[i] != '\t'; ++i) {
      if (s_[i] == '#' && i > pos_ && s_[i - 1] == ' ') break;
      if (s_[i] == ':') {
        if (i + 1 >= s_.size() || IsBlankOrEnd(s_[i + 1])) return i;
        if (colon_seen) *colon_seen = true;
      }
    }
    return std::string_view::npos;
  }

  bool LineHoldsKey() const { return !StartsNonPlain() && KeyEnd() != std::string_view::npos; }

  // Quotes, collections and YAML's indicator characters cannot start a plain word or key.
  bool StartsNonPlain() const {
    const char c = Peek();
    switch (c) {
      case '"':
      case '\'':
      case '[':
      case ']':
      case '{':
      case '}':
      case ',':
      case '#':
      case '&':
      case '*':
      case '!':
      case '|':
      case '>':
      case '%':
      case '@':
      case '`':
        return true;
      case '-':
      case '?':
      case ':':
        return IsBlankOrEnd(Peek(1));
      default:
        return false;
    }
  }

  void CheckPlainStart() const {
    if (!StartsNonPlain()) return;
    const char c = Peek();
    if (c == '&' || c == '*') Fail("anchors and aliases (& *) are not supported");
    if (c == '|' || c == '>') Fail("block scalars (| >) are not supported");
    if (c == '?') Fail("complex keys (?) are not supported");
    if (c == '-') Fail("a sequence cannot start on the line of its key");
    Fail(std::string("unexpected '") + c + "'");
  }

  std::string ParseBlockKey() {
    if (Peek() == '"' || Peek() == '\'') Fail("quoted keys are not supported");
    if (AtSeqItem()) Fail("a sequence item where a key was expected");
    if (StartsNonPlain()) Fail(std::string("expected a key, got '") + Peek() + "'");
    bool colon_seen = false;
    const size_t end = KeyEnd(&colon_seen);
    if (end == std::string_view::npos) {
      Fail(colon_seen ? "expected a space after ':'" : "expected ':' after key");
    }
    const std::string_view key = TrimRight(s_.substr(pos_, end - pos_));
    pos_ = end + 1;
    return std::string(key);
  }

  // A node of `kind` starting here.
  Node Start(Kind kind) const {
    Node n;
    n.kind = kind;
    n.line = line_;
    return n;
  }

  // At the start of the line after an entry of a block collection indented by `indent`: true
  // when the collection ends here (the end, a marker, a line indented less). A line indented
  // more belongs to nothing: an error.
  bool BlockEnds(int indent, const char* entries) const {
    if (AtEnd() || AtMarker("---") || AtMarker("...") || Column() < indent) return true;
    if (Column() > indent) {
      Fail(std::string("unexpected indentation (deeper than the ") + entries + " above)");
    }
    return false;
  }

  Node ParseBlockMap(int depth) {
    CheckDepth(depth);
    const int indent = Column();
    Node map = Start(Kind::kMap);
    std::unordered_set<std::string> seen;
    do {
      std::string key = ParseBlockKey();
      if (!seen.insert(key).second) Fail("duplicate key " + key);
      Node value = ParseValue(indent, depth, Context::kMapValue);
      map.keys.push_back(std::move(key));
      map.items.push_back(std::move(value));
    } while (!BlockEnds(indent, "keys"));
    return map;
  }

  Node ParseBlockSeq(int depth) {
    CheckDepth(depth);
    const int indent = Column();
    Node seq = Start(Kind::kSeq);
    do {
      ++pos_;  // the '-'
      seq.items.push_back(ParseValue(indent, depth, Context::kSeqItem));
      // A key at the same indent is the next key of the mapping this sequence belongs to.
    } while (!BlockEnds(indent, "'-'") && AtSeqItem());
    return seq;
  }

  // At the first character of a node on a content line (after SkipToContent, or after "- ").
  // Returns with the cursor at the start of the next content line (or the end).
  Node ParseBlockNode(int parent_indent, int depth, const std::string& tag) {
    if (AtSeqItem()) return ParseBlockSeq(depth + 1);
    if (LineHoldsKey()) return ParseBlockMap(depth + 1);
    Node n = ParseInlineValue(parent_indent, depth, tag);
    EndLine("unexpected text after the value");
    SkipToContent();
    return n;
  }

  // After "key:" or "-": the value on the rest of the line, or on the lines below it.
  Node ParseValue(int parent_indent, int depth, Context context) {
    SkipSpaces();
    const int line = line_;
    std::string tag;
    if (Peek() == '!') {
      tag = ParseTag();
      SkipSpaces();
    }
    Node n;
    if (AtLineEnd()) {
      EndLine("unexpected text");
      SkipToContent();
      // A value below is indented more than its key; a sequence may also sit at the key's
      // own indent ("data:\n- 1\n- 2").
      const bool below = !AtEnd() && !AtMarker("---") && !AtMarker("...") &&
                         (Column() > parent_indent || (context == Context::kMapValue &&
                                                       Column() == parent_indent && AtSeqItem()));
      if (below) {
        if (Peek() == '!') Fail("a tag goes on the line of its key");
        n = ParseBlockNode(parent_indent, depth, tag);
      } else {
        n.line = line;  // kNull: "key:" with nothing after it
      }
    } else if (context == Context::kSeqItem && (AtSeqItem() || LineHoldsKey())) {
      n = ParseBlockNode(parent_indent, depth, tag);  // "- - x" or "- key: value"
    } else {
      n = ParseInlineValue(parent_indent, depth, tag);
      EndLine("unexpected text after the value");
      SkipToContent();
    }
    if (!tag.empty()) ApplyTag(tag, line, &n);
    return n;
  }

  // A scalar or a flow collection starting on the current line, in block context.
  Node ParseInlineValue(int parent_indent, int depth, const std::string& tag) {
    const char c = Peek();
    if (c == '[' || c == '{') return ParseFlow(parent_indent, depth + 1);
    if (c == '"' || c == '\'') {
      Node n = ParseQuoted();
      SkipSpaces();
      if (Peek() == ':') Fail("quoted keys are not supported");
      return n;
    }
    CheckPlainStart();
    const size_t start = pos_;
    size_t end = start;  // one past the last non-space character
    while (!AtEnd() && !AtNewline() && !AtComment()) {
      const char ch = Peek();
      if (ch == '\t') Fail(kTabMessage);
      if (ch == ':' && IsBlankOrEnd(Peek(1))) {
        Fail("a value cannot hold ': ' (quote it, or put a nested mapping on the lines below)");
      }
      ++pos_;
      if (ch != ' ') end = pos_;
    }
    return Plain(s_.substr(start, end - start), tag);
  }

  Node ParseQuoted() {
    const char quote = Peek();
    Node n = Start(Kind::kString);
    ++pos_;
    for (;;) {
      if (AtEnd() || AtNewline()) Fail("unterminated string (quoted strings end on their line)");
      const char c = Peek();
      ++pos_;
      if (c == '\t') Fail(kTabMessage);
      if (c == quote) {
        if (quote == '\'' && Peek() == '\'') {  // '' is a quote inside '...'
          n.text += '\'';
          ++pos_;
          continue;
        }
        return n;
      }
      if (quote == '"' && c == '\\') {
        if (AtEnd() || AtNewline()) Fail("unterminated string (quoted strings end on their line)");
        const char e = Peek();
        ++pos_;
        switch (e) {
          case '\\':
          case '"':
          case '\'':
          case '/':
            n.text += e;
            break;
          case 'n':
            n.text += '\n';
            break;
          case 'r':
            n.text += '\r';
            break;
          case 't':
            n.text += '\t';
            break;
          default:
            Fail(std::string("unsupported escape \\") + e + " in a string");
        }
        continue;
      }
      n.text += c;
    }
  }

  // Spaces, line ends and comments inside [ ] or { }. Continuation lines must be indented
  // more than the key the collection belongs to, as YAML requires.
  void SkipFlowSpace(int parent_indent, char open, int open_line) {
    for (;;) {
      SkipSpaces();
      if (AtComment()) SkipComment();
      if (AtNewline()) {
        ConsumeNewline();
        SkipSpaces();
        if (!AtLineEnd() && Column() <= parent_indent) {
          Fail(std::string("a line inside '") + open + "' must be indented more than its key");
        }
        continue;
      }
      if (AtEnd()) {
        line_ = open_line;
        Fail(std::string("'") + open + "' is never closed");
      }
      return;
    }
  }

  Node ParseFlow(int parent_indent, int depth) {
    CheckDepth(depth);
    const char open = Peek();
    const char close = open == '[' ? ']' : '}';
    const int open_line = line_;
    Node n = Start(open == '[' ? Kind::kSeq : Kind::kMap);
    ++pos_;
    std::unordered_set<std::string_view> seen;
    bool need_comma = false;
    for (;;) {
      SkipFlowSpace(parent_indent, open, open_line);
      const char c = Peek();
      if (c == close) {
        ++pos_;
        return n;
      }
      if (c == ']' || c == '}') Fail(std::string("expected '") + close + "', got '" + c + "'");
      if (need_comma) {
        if (c != ',') Fail(std::string("expected ',' or '") + close + "'");
        ++pos_;
        need_comma = false;
        continue;
      }
      if (c == ',') Fail("empty element (',' with nothing before it)");
      if (n.kind == Kind::kMap) {
        const std::string_view key = ParseFlowKey();
        if (!seen.insert(key).second) Fail("duplicate key " + std::string(key));
        n.keys.emplace_back(key);
        SkipFlowSpace(parent_indent, open, open_line);
      }
      n.items.push_back(ParseFlowValue(parent_indent, depth, open, open_line));
      need_comma = true;
    }
  }

  // "key:" inside { }; OpenCV writes flow mappings without a space after the ':'.
  std::string_view ParseFlowKey() {
    if (Peek() == '"' || Peek() == '\'') Fail("quoted keys are not supported");
    if (StartsNonPlain()) Fail(std::string("expected a key, got '") + Peek() + "'");
    const size_t start = pos_;
    while (!IsFlowStop(Peek()) && Peek() != ':') ++pos_;
    const size_t end = pos_;
    if (end == start) Fail("empty key");
    SkipSpaces();
    if (Peek() != ':') Fail("expected ':' after key");
    ++pos_;
    return s_.substr(start, end - start);
  }

  Node ParseFlowValue(int parent_indent, int depth, char open, int open_line) {
    const int line = line_;
    std::string tag;
    if (Peek() == '!') {
      tag = ParseTag();
      SkipFlowSpace(parent_indent, open, open_line);
    }
    Node n;
    const char c = Peek();
    if (c == '[' || c == '{') {
      n = ParseFlow(parent_indent, depth + 1);
    } else if (c == '"' || c == '\'') {
      n = ParseQuoted();
    } else if (c == ',' || c == ']' || c == '}') {
      Fail("missing value");
    } else {
      CheckPlainStart();
      const size_t start = pos_;
      while (!IsFlowStop(Peek())) ++pos_;
      n = Plain(s_.substr(start, pos_ - start), tag);
    }
    if (!tag.empty()) ApplyTag(tag, line, &n);
    return n;
  }

  std::string ParseTag() {
    ++pos_;
    if (Peek() == '!') {
      ++pos_;
    } else if (Peek() == '<') {
      Fail("verbatim tags (!<...>) are not supported");
    }
    const size_t start = pos_;
    while (IsTagChar(Peek())) ++pos_;
    if (pos_ == start) Fail("empty tag");
    if (!IsBlankOrEnd(Peek()) && Peek() != ',' && Peek() != ']' && Peek() != '}') {
      Fail(std::string("unexpected '") + Peek() + "' in a tag");
    }
    return std::string(s_.substr(start, pos_ - start));
  }

  // The standard tags say what the value must be; other tags (opencv-matrix) are kept.
  void ApplyTag(const std::string& tag, int line, Node* n) const {
    n->tag = tag;
    auto fail = [&](const char* what) {
      throw ParseError(line, "!!" + tag + " value is not " + what);
    };
    if (tag == "str") {
      if (n->kind == Kind::kNull) n->kind = Kind::kString;
      if (n->kind != Kind::kString) fail("a string");
    } else if (tag == "int") {
      if (n->kind != Kind::kInt) fail("an integer");
    } else if (tag == "float") {
      if (!n->IsNumber()) fail("a number");
      n->kind = Kind::kReal;
    } else if (tag == "seq") {
      if (n->kind != Kind::kSeq) fail("a sequence");
    } else if (tag == "map") {
      if (n->kind != Kind::kMap) fail("a map");
    }
  }

  // Types a plain word (see the header). "!!str" keeps it a string whatever it looks like.
  Node Plain(std::string_view token, const std::string& tag) const {
    Node n = Start(Kind::kString);
    n.text = std::string(token);
    if (tag == "str") return n;
    const bool negative = token[0] == '-';
    const std::string_view unsigned_part =
        token[0] == '-' || token[0] == '+' ? token.substr(1) : token;
    if (AllDigits(unsigned_part)) {
      if (unsigned_part.size() > 1 && unsigned_part[0] == '0') {
        Fail("'" + n.text +
             "': a leading zero is ambiguous (octal to OpenCV, decimal in YAML 1.2); write it "
             "without");
      }
      long long value = 0;
      const char* end = unsigned_part.data() + unsigned_part.size();
      const auto [ptr, ec] = std::from_chars(unsigned_part.data(), end, value);
      if (negative) value = -value;
      if (ec != std::errc() || ptr != end || value > std::numeric_limits<int>::max() ||
          value < std::numeric_limits<int>::min()) {
        Fail("integer " + n.text + " is out of range");
      }
      n.kind = Kind::kInt;
      n.number = static_cast<double>(value);
    } else if (IsDecimal(unsigned_part)) {
      // std::from_chars ignores the locale (strtod would read "7,07" in a German locale).
      double value = 0.0;
      const char* end = unsigned_part.data() + unsigned_part.size();
      const auto [ptr, ec] = std::from_chars(unsigned_part.data(), end, value);
      if (ec != std::errc() || ptr != end) Fail("number " + n.text + " is out of range");
      n.kind = Kind::kReal;
      n.number = negative ? -value : value;
    } else if (EqualsIgnoringCase(unsigned_part, ".inf")) {
      n.kind = Kind::kReal;
      n.number = negative ? -std::numeric_limits<double>::infinity()
                          : std::numeric_limits<double>::infinity();
    } else if (EqualsIgnoringCase(token, ".nan")) {  // OpenCV writes ".Nan"
      n.kind = Kind::kReal;
      n.number = std::numeric_limits<double>::quiet_NaN();
    }
    return n;
  }

  std::string_view s_;
  size_t pos_ = 0;
  size_t line_start_ = 0;
  int line_ = 1;
};

}  // namespace

const Node* Node::Find(std::string_view key) const {
  if (kind != Kind::kMap) return nullptr;
  for (size_t i = 0; i < keys.size(); ++i) {
    if (keys[i] == key) return &items[i];
  }
  return nullptr;
}

const char* KindName(Node::Kind kind) {
  switch (kind) {
    case Kind::kNull:
      return "nothing";
    case Kind::kInt:
      return "an integer";
    case Kind::kReal:
      return "a real number";
    case Kind::kString:
      return "a string";
    case Kind::kSeq:
      return "a sequence";
    case Kind::kMap:
      return "a map";
  }
  return "nothing";
}

Node Parse(std::string_view text) { return Parser(text).ParseDocument(); }

}  // namespace foeground::yaml
