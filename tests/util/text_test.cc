#include "util/text.h"

#include <string>

#include <gtest/gtest.h>

namespace armtwin::util {
namespace {

TEST(TextTest, PrintableKeepsUtf8AndEscapesTheRest) {
  EXPECT_EQ(Printable("arm0"), "arm0");
  EXPECT_EQ(Printable("0.5 N\u00b7m"), "0.5 N\u00b7m");  // a valid two-byte sequence stays
  EXPECT_EQ(Printable("ok\xff"), "ok\\xff");
  EXPECT_EQ(Printable(std::string("a\0b", 3)), "a\\x00b");
  EXPECT_EQ(Printable("line\nnext\t"), "line\\x0anext\\x09");
  EXPECT_EQ(Printable(Printable("ok\xff")), "ok\\xff");  // shown twice, alike
  EXPECT_EQ(Printable("\xc0\xaf"), "\\xc0\\xaf");          // an overlong '/'
  EXPECT_EQ(Printable("\xed\xa0\x80"), "\\xed\\xa0\\x80");  // a surrogate
  EXPECT_EQ(Printable("\xe2\x82"), "\\xe2\\x82");           // cut short
  EXPECT_EQ(Printable("abcdef", 4), "abcd...");
  // Cut at a character, never inside one.
  EXPECT_EQ(Printable("ab\u00b7", 3), "ab...");
}

TEST(TextTest, PrintableIsAlwaysValidUtf8) {
  std::string every_byte;
  for (int b = 0; b < 256; ++b) every_byte += static_cast<char>(b);
  const std::string shown = Printable(every_byte, 10000);
  EXPECT_TRUE(IsValidUtf8(shown));
  for (char c : shown) EXPECT_FALSE(static_cast<unsigned char>(c) < 0x20) << shown;
  EXPECT_FALSE(IsValidUtf8(every_byte));
  EXPECT_TRUE(IsValidUtf8("\xf0\x9f\x98\x80"));
  EXPECT_FALSE(IsValidUtf8("\xf4\x90\x80\x80"));  // beyond U+10FFFF
}

}  // namespace
}  // namespace armtwin::util
