#include "util/format.h"

#include <cmath>
#include <string>

#include <gtest/gtest.h>

namespace armtwin::util {
namespace {

TEST(FormatTest, FormatDoubleRoundTrips) {
  for (double x : {0.1, -1.0 / 3.0, 1e-300, 6.02214076e23, std::nextafter(1.0, 2.0)}) {
    EXPECT_EQ(std::stod(FormatDouble(x)), x);
  }
}

}  // namespace
}  // namespace armtwin::util
