#include "foeground/io/yaml_reader.h"

#include <chrono>
#include <cmath>
#include <fstream>
#include <iterator>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

namespace foeground::yaml {
namespace {

using Kind = Node::Kind;

Node ParseOk(const std::string& text) {
  try {
    return Parse(text);
  } catch (const ParseError& e) {
    ADD_FAILURE() << "line " << e.line() << ": " << e.what() << "\n" << text;
    return Node();
  }
}

const Node& Get(const Node& map, const std::string& key) {
  static const Node kMissing;
  const Node* n = map.Find(key);
  EXPECT_NE(n, nullptr) << "no key " << key;
  return n ? *n : kMissing;
}

std::vector<double> Numbers(const Node& seq) {
  std::vector<double> out;
  EXPECT_EQ(seq.kind, Kind::kSeq);
  for (const Node& e : seq.items) {
    EXPECT_TRUE(e.IsNumber()) << e.text;
    out.push_back(e.number);
  }
  return out;
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(std::string(FOEGROUND_SOURCE_DIR) + "/" + path, std::ios::binary);
  EXPECT_TRUE(in.good()) << path;
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// The file OpenCV's calibration sample writes (a fuzz seed), and parts of the sample's other
// output: comments, an image_points matrix with a quoted element type.
TEST(YamlReader, ReadsAnOpenCvCalibrationFile) {
  const Node root = ParseOk(ReadFile("fuzz/corpus/calibration_opencv_yaml/sample.yaml") +
                            "# flags: +zero_tangent_dist\n"
                            "image_points: !!opencv-matrix\n"
                            "   rows: 1\n   cols: 2\n   dt: \"2f\"\n"
                            "   data: [ 1.5e+01, 2.5e+01, 3.5e+01, 4.5e+01 ]\n");
  ASSERT_EQ(root.kind, Kind::kMap);
  EXPECT_EQ(root.keys,
            (std::vector<std::string>{
                "calibration_time", "nr_of_frames", "image_width", "image_height", "board_width",
                "board_height", "square_size", "flags", "camera_matrix", "distortion_coefficients",
                "avg_reprojection_error", "camera_height", "fps", "image_points"}));
  EXPECT_EQ(Get(root, "calibration_time").kind, Kind::kString);
  EXPECT_EQ(Get(root, "calibration_time").text, "Sat 01 Jan 2022 10:00:00 AM UTC");
  EXPECT_EQ(Get(root, "image_width").kind, Kind::kInt);
  EXPECT_EQ(Get(root, "image_width").number, 1280);
  EXPECT_EQ(Get(root, "image_width").line, 5);
  const Node& k = Get(root, "camera_matrix");
  EXPECT_EQ(k.kind, Kind::kMap);
  EXPECT_EQ(k.tag, "opencv-matrix");
  EXPECT_EQ(Get(k, "rows").number, 3);
  EXPECT_EQ(Get(k, "dt").text, "d");
  EXPECT_EQ(Numbers(Get(k, "data")),
            (std::vector<double>{1157.25, 0, 666.125, 0, 1152.5, 389.75, 0, 0, 1}));
  EXPECT_EQ(Get(Get(root, "image_points"), "dt").text, "2f");
  EXPECT_EQ(Get(root, "fps").kind, Kind::kReal);
  EXPECT_EQ(Get(root, "fps").number, 25.0);
}

TEST(YamlReader, ReadsRosCameraInfoWithBlockSequencesCrLfAndQuotes) {
  const std::string text =
      "\xEF\xBB\xBF"  // byte-order mark
      "image_width: 640  # trailing comment\r\n"
      "camera_name: 'it''s cam #1'\r\n"
      "camera_matrix:\r\n"
      "  rows: 3\r\n"
      "  data:\r\n"
      "  - 1\r\n"
      "  -   2.5\r\n"
      "\r\n"
      "  # a comment between items\r\n"
      "  - -3\r\n"
      "  cols: 3\r\n"
      "distortion_model: \"plumb_bob\"\r\n"
      "empty:\r\n"
      "escaped: \"a\\\"b\\\\c\\td\\n\"\r\n";
  const Node root = ParseOk(text);
  EXPECT_EQ(Get(root, "image_width").number, 640);
  EXPECT_EQ(Get(root, "camera_name").text, "it's cam #1");
  const Node& k = Get(root, "camera_matrix");
  EXPECT_EQ(k.keys, (std::vector<std::string>{"rows", "data", "cols"}));
  EXPECT_EQ(Numbers(Get(k, "data")), (std::vector<double>{1, 2.5, -3}));
  EXPECT_EQ(Get(k, "data").items[2].line, 10);
  EXPECT_EQ(Get(root, "distortion_model").text, "plumb_bob");
  EXPECT_EQ(Get(root, "empty").kind, Kind::kNull);
  EXPECT_EQ(Get(root, "escaped").text, "a\"b\\c\td\n");
}

TEST(YamlReader, ReadsFlowCollectionsNestedAndSpanningLines) {
  const Node root = ParseOk(
      "m: {rows: 2, cols:1, data: [1, 2,],}\n"
      "nested: [[1, 2], [], {a: [x, 'y z']}]\n"
      "wrapped: [ 1,  # first\n"
      "    2\n"
      "    , 3 ]\n"
      "seq:\n"
      "  - a: 1\n"
      "    b: [2]\n"
      "  - - 3\n"
      "    - 4\n"
      "  -\n"
      "  - !!opencv-matrix\n"
      "    rows: 1\n"
      "...\n");
  const Node& m = Get(root, "m");
  EXPECT_EQ(m.keys, (std::vector<std::string>{"rows", "cols", "data"}));
  EXPECT_EQ(Numbers(Get(m, "data")), (std::vector<double>{1, 2}));
  const Node& nested = Get(root, "nested");
  ASSERT_EQ(nested.items.size(), 3u);
  EXPECT_EQ(Numbers(nested.items[0]), (std::vector<double>{1, 2}));
  EXPECT_TRUE(nested.items[1].items.empty());
  EXPECT_EQ(Get(nested.items[2], "a").items[1].text, "y z");
  EXPECT_EQ(Numbers(Get(root, "wrapped")), (std::vector<double>{1, 2, 3}));
  const Node& seq = Get(root, "seq");
  ASSERT_EQ(seq.items.size(), 4u);
  EXPECT_EQ(Get(seq.items[0], "a").number, 1);
  EXPECT_EQ(Numbers(Get(seq.items[0], "b")), (std::vector<double>{2}));
  EXPECT_EQ(Numbers(seq.items[1]), (std::vector<double>{3, 4}));
  EXPECT_EQ(seq.items[2].kind, Kind::kNull);
  EXPECT_EQ(seq.items[3].tag, "opencv-matrix");
  EXPECT_EQ(Get(seq.items[3], "rows").number, 1);
}

TEST(YamlReader, TypesPlainScalarsAsOpenCvDoes) {
  struct Case {
    const char* token;
    Kind kind;
    double number;
  };
  const double inf = std::numeric_limits<double>::infinity();
  const std::vector<Case> cases = {
      {"0", Kind::kInt, 0},         {"-0", Kind::kInt, 0},
      {"+5", Kind::kInt, 5},        {"-2147483648", Kind::kInt, -2147483648.0},
      {"1.", Kind::kReal, 1},       {".5", Kind::kReal, 0.5},
      {"-.5", Kind::kReal, -0.5},   {"+.5", Kind::kReal, 0.5},
      {"1e5", Kind::kReal, 1e5},    {"1.5E-3", Kind::kReal, 1.5e-3},
      {"0.00000", Kind::kReal, 0},  {"007.5", Kind::kReal, 7.5},
      {".inf", Kind::kReal, inf},   {"-.Inf", Kind::kReal, -inf},
      {"nan", Kind::kString, 0},    {"inf", Kind::kString, 0},
      {"true", Kind::kString, 0},   {"~", Kind::kString, 0},
      {"0x1A", Kind::kString, 0},   {"5.5.5", Kind::kString, 0},
      {"1e", Kind::kString, 0},     {"12abc", Kind::kString, 0},
      {"-x", Kind::kString, 0},     {"d", Kind::kString, 0},
      {"a b  c", Kind::kString, 0}, {"10:00:00", Kind::kString, 0},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.token);
    const Node root =
        ParseOk(std::string("v: ") + c.token + "\nw: [" +
                (std::string(c.token).find(' ') == std::string::npos ? c.token : "x") + "]\n");
    const Node& v = Get(root, "v");
    EXPECT_EQ(v.kind, c.kind) << KindName(v.kind);
    if (c.kind != Kind::kString) EXPECT_EQ(v.number, c.number);
    if (c.kind == Kind::kString) EXPECT_EQ(v.text, c.token);
    if (std::string(c.token).find(' ') == std::string::npos) {
      EXPECT_EQ(Get(root, "w").items.at(0).kind, c.kind);
    }
  }
  EXPECT_TRUE(std::isnan(Get(ParseOk("v: .nan\n"), "v").number));
  EXPECT_EQ(Get(ParseOk("v: '5'\n"), "v").kind, Kind::kString);
  EXPECT_EQ(Get(ParseOk("v: !!str 010\n"), "v").text, "010");
  EXPECT_EQ(Get(ParseOk("v: !!float 5\n"), "v").kind, Kind::kReal);
  EXPECT_EQ(Get(ParseOk("v: !!int 5\n"), "v").kind, Kind::kInt);
}

TEST(YamlReader, AcceptsDirectivesMarkersAndEmptyDocuments) {
  for (const char* text : {"%YAML:1.0\na: 1\n", "%YAML 1.2\n---\na: 1\n...\n", "---\na: 1\n",
                           "a: 1", "  a: 1\n  b: 2\n", "{a: 1}\n"}) {
    SCOPED_TRACE(text);
    EXPECT_EQ(Get(ParseOk(text), "a").number, 1);
  }
  for (const char* text : {"", "\n\n", "# only a comment\n", "%YAML:1.0\n---\n", "---\n...\n"}) {
    SCOPED_TRACE(text);
    const Node root = ParseOk(text);
    EXPECT_EQ(root.kind, Kind::kMap);
    EXPECT_TRUE(root.keys.empty());
  }
}

struct Malformed {
  std::string text;
  int line;
  std::string message;  // what() must contain this
};

TEST(YamlReader, MalformedInputsGiveTheLineAndWhatIsWrong) {
  const std::vector<Malformed> cases = {
      {"a: 1\nb 2\n", 2, "expected ':' after key"},
      {"a: 1\nb:2\n", 2, "expected a space after ':'"},
      {"a: 1\n  b: 2\n", 2, "unexpected indentation"},
      {"a:\n  b: 1\n c: 2\n", 3, "unexpected indentation"},
      {"a: 1\na: 2\n", 2, "duplicate key a"},
      {"m: {x: 1, x: 2}\n", 1, "duplicate key x"},
      {"a: [1, 2\n", 1, "'[' is never closed"},
      {"a: [1 2]\n", 1, "expected ',' or ']'"},
      {"a: [1,\n  2 3]\n", 2, "expected ',' or ']'"},
      {"a: [1,,2]\n", 1, "empty element"},
      {"a: [1}\n", 1, "expected ']', got '}'"},
      {"a: [1,\n2]\n", 2, "must be indented more than its key"},
      {"a: {b}\n", 1, "expected ':' after key"},
      {"a: {b: }\n", 1, "missing value"},
      {"a: [1] x\n", 1, "unexpected text after the value"},
      {"a: 'x\n", 1, "unterminated string"},
      {"a: \"x\\q\"\n", 1, "unsupported escape \\q"},
      {"\"a\": 1\n", 1, "quoted keys are not supported"},
      {"a: b: c\n", 1, "a value cannot hold ': '"},
      {"a: - 1\n", 1, "a sequence cannot start on the line of its key"},
      {"- 1\n- 2\n", 1, "the top level must be key: value pairs, not a sequence"},
      {"[1, 2]\n", 1, "the top level must be key: value pairs, not a sequence"},
      {"a: &x 1\n", 1, "anchors and aliases"},
      {"a: *x\n", 1, "anchors and aliases"},
      {"a: |\n  text\n", 1, "block scalars"},
      {"? a\n", 1, "expected a key, got '?'"},
      {"a: 1\n\tb: 2\n", 2, "tab character"},
      {"a:\t1\n", 1, "expected a space after ':'"},
      {"a: 1\r2\n", 1, "carriage return without a line feed"},
      {std::string("a: 1\nb: \x01\n"), 2, "control character 0x01"},
      {std::string("a: 1\nb: \0\n", 9), 2, "NUL byte"},
      {"a: 010\n", 1, "a leading zero is ambiguous"},
      {"a: 99999999999\n", 1, "integer 99999999999 is out of range"},
      {"a: 1e999\n", 1, "number 1e999 is out of range"},
      {"a: !!int 1.5\n", 1, "!!int value is not an integer"},
      {"a: !!float x\n", 1, "!!float value is not a number"},
      {"a: !<tag:x> 1\n", 1, "verbatim tags"},
      {"a: !!\n", 1, "empty tag"},
      {"%YAML:2.0\na: 1\n", 1, "unsupported %YAML directive"},
      {"%TAG ! x\na: 1\n", 1, "unsupported directive"},
      {"a: 1\n%YAML:1.0\n", 2, "expected a key, got '%'"},
      {"---\na: 1\n---\nb: 2\n", 3, "a second '---'"},
      {"a: 1\n...\nb: 2\n", 3, "text after the end of the document"},
      {"--- x\na: 1\n", 1, "unexpected text after '---'"},
      {"  a: 1\nb: 2\n", 2, "indented less than the top-level keys"},
      {"a:\n  !!opencv-matrix\n  rows: 1\n", 2, "a tag goes on the line of its key"},
  };
  for (const Malformed& c : cases) {
    SCOPED_TRACE(c.text);
    try {
      const Node root = Parse(c.text);
      ADD_FAILURE() << "accepted, " << root.keys.size() << " keys";
    } catch (const ParseError& e) {
      EXPECT_EQ(e.line(), c.line) << e.what();
      EXPECT_NE(std::string(e.what()).find(c.message), std::string::npos) << e.what();
      EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << e.what();
    }
  }
}

TEST(YamlReader, NestingIsCapped) {
  auto nested = [](int levels) {
    return "a: " + std::string(levels, '[') + std::string(levels, ']') + "\n";
  };
  EXPECT_NO_THROW(Parse(nested(kMaxDepth - 1)));  // the root mapping is one level
  EXPECT_THROW(Parse(nested(kMaxDepth)), ParseError);
  std::string block = "a:\n";
  for (int i = 1; i <= kMaxDepth; ++i) block += std::string(2 * i, ' ') + "a:\n";
  try {
    Parse(block);
    FAIL() << "accepted";
  } catch (const ParseError& e) {
    EXPECT_NE(std::string(e.what()).find("nesting deeper than 32 levels"), std::string::npos);
  }
  // Far too deep for a recursive reader without a cap: must fail at once, not overflow the stack.
  EXPECT_THROW(Parse("a: " + std::string(1 << 20, '[')), ParseError);
  EXPECT_THROW(Parse(std::string(1 << 20, '{')), ParseError);
}

// OpenCV 4.6's YAML reader never returns on these (found by fuzzing); ours must refuse them at
// once with the line.
TEST(YamlReader, FormerOpenCvHangsFailFast) {
  const std::vector<Malformed> cases = {
      // The first, refused by a line check before this reader existed.
      {"%YAML:1.0\n----------ml ?>?>\n<o---m-----------------------------9\ne", 2,
       "expected ':' after key"},
      // The second as the fuzzer found it (fuzz/corpus/calibration_opencv_yaml/opencv-hang-2.yaml),
      // then reduced to what still hangs OpenCV.
      {std::string("%YAML:1.th: 12trix: !!opencv-mat2ix\n   rows: 3\n ") + std::string(26, '\n') +
           "<!--" + std::string(18, '\n') + "\b\n\n\n\n\r" + std::string(18, '\n') +
           "caaemMAr Uw\x82_ms",
       47, "control character 0x08"},
      {"%YAML:1.0\n s:3\n<!--\n\n", 2, "expected a space after ':'"},
      // A third, from reading OpenCV's stream loop: a '-' line after the first document.
      {"%YAML:1.0\na: 1\n...\n-x\n", 4, "text after the end of the document"},
  };
  EXPECT_EQ(cases[1].text, ReadFile("fuzz/corpus/calibration_opencv_yaml/opencv-hang-2.yaml"));
  for (const Malformed& c : cases) {
    SCOPED_TRACE(c.text);
    const auto start = std::chrono::steady_clock::now();
    try {
      Parse(c.text);
      ADD_FAILURE() << "accepted";
    } catch (const ParseError& e) {
      EXPECT_EQ(e.line(), c.line) << e.what();
      EXPECT_NE(std::string(e.what()).find(c.message), std::string::npos) << e.what();
    }
    EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(1));
  }
}

// Large inputs stay fast: one pass, no rescanning (a quadratic reader takes minutes on these).
TEST(YamlReader, LargeInputsAreReadInOnePass) {
  std::string seq = "data: [";
  for (int i = 0; i < 200000; ++i) seq += "1.5, ";
  seq += "]\n";
  std::string keys;
  for (int i = 0; i < 50000; ++i)
    keys += "k" + std::to_string(i) + ": [" + std::to_string(i) + "]\n";
  std::string long_line = "a: " + std::string(1 << 21, 'x') + "\n";
  const auto start = std::chrono::steady_clock::now();
  EXPECT_EQ(Get(ParseOk(seq), "data").items.size(), 200000u);
  EXPECT_EQ(ParseOk(keys).keys.size(), 50000u);
  EXPECT_EQ(Get(ParseOk(long_line), "a").text.size(), 1u << 21);
  // Generous: about 0.2 s in a release build, a few seconds under sanitizers on a loaded machine.
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(30));
}

// What cv::FileStorage writes, our reader reads as cv::FileStorage reads it: the same tree,
// node by node. Covers the writer's layouts (block and flow, wrapped matrix rows, quoting).
void ExpectSameTree(const Node& ours, const cv::FileNode& theirs, const std::string& path) {
  SCOPED_TRACE(path);
  if (theirs.isMap()) {
    ASSERT_EQ(ours.kind, Kind::kMap);
    ASSERT_EQ(ours.keys.size(), theirs.size());
    size_t i = 0;
    for (const cv::FileNode& child : theirs) {
      EXPECT_EQ(ours.keys[i], child.name());
      ExpectSameTree(ours.items[i], child, path + "." + child.name());
      ++i;
    }
  } else if (theirs.isSeq()) {
    ASSERT_EQ(ours.kind, Kind::kSeq);
    ASSERT_EQ(ours.items.size(), theirs.size());
    for (size_t i = 0; i < ours.items.size(); ++i) {
      ExpectSameTree(ours.items[i], theirs[static_cast<int>(i)],
                     path + "[" + std::to_string(i) + "]");
    }
  } else if (theirs.isInt()) {
    ASSERT_EQ(ours.kind, Kind::kInt);
    EXPECT_EQ(ours.number, static_cast<int>(theirs));
  } else if (theirs.isReal()) {
    ASSERT_EQ(ours.kind, Kind::kReal);
    const double v = static_cast<double>(theirs);
    if (std::isnan(v)) {
      EXPECT_TRUE(std::isnan(ours.number));
    } else {
      EXPECT_EQ(ours.number, v);
    }
  } else if (theirs.isString()) {
    ASSERT_EQ(ours.kind, Kind::kString);
    EXPECT_EQ(ours.text, static_cast<std::string>(theirs));
  } else {
    EXPECT_EQ(ours.kind, Kind::kNull);
  }
}

TEST(YamlReader, ReadsWhatOpenCvWritesAsOpenCvReadsIt) {
  cv::FileStorage out(
      ".yaml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
  out.writeComment("a comment\nover two lines");
  out << "int" << 42 << "negative" << -7 << "real" << 0.1 << "whole_real" << 25.0;
  out << "tiny" << 1e-300 << "huge" << -1.7976931348623157e308;
  out << "inf" << std::numeric_limits<double>::infinity() << "nan"
      << std::numeric_limits<double>::quiet_NaN();
  out << "text"
      << "plain words"
      << "quoted"
      << "with \"quotes\" and: colon # hash";
  out << "number_text"
      << "123"
      << "empty_text"
      << "";
  cv::Mat k = (cv::Mat_<double>(3, 3) << 1161.8988234599478, 0, 675.37818257985577, 0,
               1157.4300076577586, 388.02293697758137, 0, 0, 1);
  out << "camera_matrix" << k;
  out << "float_matrix" << cv::Mat((cv::Mat_<float>(2, 2) << 1.5f, -2.25f, 3, 4));
  out << "big_matrix" << cv::Mat(7, 9, CV_64F, cv::Scalar(-1.0 / 3.0));
  out << "empty_matrix" << cv::Mat();
  out << "ints" << std::vector<int>{1, 2, 3};
  out << "strings" << std::vector<std::string>{"a", "b c", "1"};
  out << "nested"
      << "{"
      << "inner"
      << "{"
      << "x" << 1 << "}"
      << "list"
      << "[" << 1 << "a"
      << "]"
      << "}";
  out << "block_seq"
      << "["
      << "{"
      << "a" << 1 << "b"
      << "two"
      << "}"
      << "[:" << 1 << 2 << "]"
      << "]";
  out << "flow_map"
      << "{:"
      << "x" << 41 << "y" << 227 << "}";
  const std::string text = out.releaseAndGetString();

  const Node ours = ParseOk(text);
  cv::FileStorage in(text, cv::FileStorage::READ | cv::FileStorage::MEMORY);
  ExpectSameTree(ours, in.root(), "root");
  EXPECT_EQ(Get(ours, "camera_matrix").tag, "opencv-matrix");
}

TEST(YamlReader, FindOnlyLooksAtMaps) {
  const Node root = ParseOk("a: [1]\n");
  EXPECT_EQ(root.Find("b"), nullptr);
  EXPECT_EQ(Get(root, "a").Find("a"), nullptr);
  EXPECT_STREQ(KindName(Kind::kReal), "a real number");
}

}  // namespace
}  // namespace foeground::yaml
