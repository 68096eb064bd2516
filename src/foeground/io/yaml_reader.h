#pragma once

#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace foeground::yaml {

// A strict reader for the YAML that calibration files are written in: OpenCV FileStorage's
// `%YAML:1.0` files (with `!!opencv-matrix` nodes) and ROS camera_info files. It exists because
// OpenCV 4.6's own YAML reader never returns on some malformed inputs (found by fuzzing), and a
// calibration file is user input.
//
// The subset, and nothing else (anything outside it is a ParseError naming the line):
// - an optional `%YAML:1.x` / `%YAML 1.x` directive, an optional `---` start and `...` end
//   marker, one document whose top level is a mapping;
// - block mappings `key: value` (plain keys), block sequences `- value` (also at the key's own
//   indent, and `- key: value` items), indentation by spaces;
// - flow sequences `[a, b]` and flow mappings `{a: 1, b: 2}`, nested, spanning lines, with a
//   trailing comma allowed; elements are plain words or quoted strings (no spaces in a plain
//   flow element: "[1 2]" is an error, not the string "1 2");
// - scalars: plain (to the end of the line or a " #" comment), 'single' and "double" quoted on
//   one line (escapes \\ \" \' \/ \n \r \t);
// - tags `!!name` / `!name` before a value (`!!str`, `!!int`, `!!float`, `!!seq`, `!!map` are
//   checked, others such as `!!opencv-matrix` are kept in Node::tag);
// - comments, blank lines, a UTF-8 byte-order mark, LF or CRLF line ends.
// Refused with a message: tabs outside comments, control characters, anchors and aliases,
// block scalars (| >), complex keys (?), multi-line plain or quoted scalars, quoted keys, more
// than one document, a repeated key in one mapping, nesting deeper than kMaxDepth.
//
// Plain scalars are typed as OpenCV types them, so callers can say "must be an integer (got a
// string)": `[-+]digits` is an integer (within int's range; a leading zero, octal to OpenCV, is
// refused as ambiguous), a decimal with '.' or an exponent, or .inf/-.inf/.nan (in any case:
// OpenCV writes ".Nan"), is a real, any other word is a string (so `nan`, `true`, `~` are
// strings, as in OpenCV). A key with nothing after it is kNull.
//
// Parsing is a single pass over the text (linear time), and recursion is bounded by kMaxDepth.
// Lines and columns are ints: meant for files of kilobytes (ParseCalibration refuses more than
// 4 MiB), not gigabytes.

// Collections nested deeper than this are refused; a calibration file needs three levels.
constexpr int kMaxDepth = 32;

struct Node {
  enum class Kind { kNull, kInt, kReal, kString, kSeq, kMap };

  Kind kind = Kind::kNull;
  int line = 0;                   // 1-based line the node starts on; 0 when unknown
  std::string tag;                // explicit tag without its '!'s ("opencv-matrix"), or ""
  std::string text;               // kString: the value; plain numbers: their source text
  double number = 0.0;            // kInt (a whole number within int's range) and kReal
  std::vector<std::string> keys;  // kMap: keys[i] names items[i]; unique, in file order
  std::vector<Node> items;        // kMap: the values; kSeq: the elements

  bool IsNumber() const { return kind == Kind::kInt || kind == Kind::kReal; }
  // The value of `key` in a kMap; nullptr when absent or when this is not a map.
  const Node* Find(std::string_view key) const;
};

// "nothing", "an integer", "a real number", "a string", "a sequence", "a map" (for messages).
const char* KindName(Node::Kind kind);

// A syntax error at a line (1-based) of the text; what() is the message without the line.
class ParseError : public std::runtime_error {
 public:
  ParseError(int line, const std::string& message) : std::runtime_error(message), line_(line) {}
  int line() const { return line_; }

 private:
  int line_;
};

// Parses one document. The result is a kMap (empty for a document without content). Throws
// ParseError.
Node Parse(std::string_view text);

}  // namespace foeground::yaml
