#include "foeground/core/one_line.h"

#include <gtest/gtest.h>

namespace foeground {
namespace {

TEST(OneLine, CollapsesWhitespaceRunsAndTrims) {
  EXPECT_EQ(OneLine("  OpenCV(4.6.0) error:\n\tparse\r\n  failed  \n"),
            "OpenCV(4.6.0) error: parse failed");
  EXPECT_EQ(OneLine(""), "");
  EXPECT_EQ(OneLine(" \n\t "), "");
  EXPECT_EQ(OneLine("one"), "one");
}

}  // namespace
}  // namespace foeground
