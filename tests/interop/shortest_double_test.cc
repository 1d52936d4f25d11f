// The C formatter of the Cyclone client against armtwin's own
// (util::FormatDouble, std::to_chars): the same text for every double, so
// the client's state files can equal arm_sim's byte for byte.

#include "shortest_double.h"

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "util/format.h"

namespace armtwin::testing {
namespace {

::testing::AssertionResult FormatsAsToChars(double value) {
  char text[kShortestDoubleSize];
  const std::size_t length = FormatShortestDouble(value, text);
  const std::string expected = util::FormatDouble(value);
  if (expected == text && length == expected.size()) return ::testing::AssertionSuccess();
  char bits[32];
  std::snprintf(bits, sizeof(bits), "%a", value);
  return ::testing::AssertionFailure() << bits << ": FormatShortestDouble gives '" << text
                                       << "', std::to_chars '" << expected << "'";
}

TEST(ShortestDoubleTest, FormatsRandomBitPatternsAsToChars) {
  std::mt19937_64 random(1);
  for (int i = 0; i < 20000; ++i) {
    const std::uint64_t bits = random();
    double value = 0.0;
    std::memcpy(&value, &bits, sizeof(value));
    if (!std::isfinite(value)) continue;
    ASSERT_TRUE(FormatsAsToChars(value));
  }
}

TEST(ShortestDoubleTest, FormatsTheMagnitudesOfAnArmsStatesAsToChars) {
  std::mt19937_64 random(2);
  std::uniform_real_distribution<double> uniform(-10.0, 10.0);
  for (int i = 0; i < 20000; ++i) {
    const double x = uniform(random);
    ASSERT_TRUE(FormatsAsToChars(x));
    ASSERT_TRUE(FormatsAsToChars(x * 1e-6));
    ASSERT_TRUE(FormatsAsToChars(0.01 * i));
  }
}

// Below a power of two the doubles are twice as dense, so the shortest
// digits may lie farther from the value than the correctly rounded ones;
// past 2^53 an integer in fixed notation is printed exactly.
TEST(ShortestDoubleTest, FormatsPowersOfTwoEdgesAndLargeIntegersAsToChars) {
  for (int e = -1074; e <= 1023; ++e) ASSERT_TRUE(FormatsAsToChars(std::ldexp(1.0, e)));
  for (const double v : {0.0, -0.0, 0.001, 0.0001, 1e-5, 123456.0, 1e15, 1e16, 1e21, 1e22, 9007199254740993.0,
                         123456789012345678.0, std::numeric_limits<double>::denorm_min(),
                         std::numeric_limits<double>::max(), std::numeric_limits<double>::min(), -1.5707963267948966}) {
    EXPECT_TRUE(FormatsAsToChars(v));
  }
}

}  // namespace
}  // namespace armtwin::testing
