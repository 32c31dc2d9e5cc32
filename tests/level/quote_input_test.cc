// QuoteInput: user input repeated in messages and log lines is cut and escaped.
#include "server/level/quote_input.h"

#include <gtest/gtest.h>

#include <string>

namespace footfall::level {
namespace {

TEST(QuoteInput, ShortPrintableInputIsKeptAsIs) {
  EXPECT_EQ(QuoteInput("levels/floor.obj"), "levels/floor.obj");
  EXPECT_EQ(QuoteInput(""), "");
  EXPECT_EQ(QuoteInput("caf\xc3\xa9"), "caf\xc3\xa9");  // UTF-8 stays readable
}

TEST(QuoteInput, LongInputIsCutAtMaxCharsAndSaysHowMuchWasLeftOut) {
  const std::string input = std::string(100, 'a') + std::string(99'900, 'b');
  EXPECT_EQ(QuoteInput(input), std::string(100, 'a') + "...(99900 more bytes)");
  EXPECT_EQ(QuoteInput("abcdef", 3), "abc...(3 more bytes)");
  EXPECT_EQ(QuoteInput("abc", 3), "abc");  // exactly max_chars: nothing left out
}

TEST(QuoteInput, ControlBytesAndBackslashAreEscaped) {
  EXPECT_EQ(QuoteInput(std::string("a\0b", 3)), "a\\0b");
  EXPECT_EQ(QuoteInput("line\nnext\r\ttab"), "line\\nnext\\r\\ttab");
  EXPECT_EQ(QuoteInput("\x1b[31m\x7f"), "\\x1b[31m\\x7f");
  EXPECT_EQ(QuoteInput("C:\\dir"), "C:\\\\dir");
}

TEST(QuoteInput, TheResultIsBoundedWhateverTheInput) {
  const std::string worst(1'000'000, '\x01');  // every byte escaped to 4
  EXPECT_LE(QuoteInput(worst).size(), 100u * 4 + 30);
}

}  // namespace
}  // namespace footfall::level
