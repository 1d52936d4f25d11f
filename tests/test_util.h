#pragma once

/// @file
/// Helpers shared by the tests.

#include <cmath>
#include <cstdlib>
#include <functional>
#include <sstream>
#include <stdexcept>
#include <string>

#include <Eigen/Core>
#include <gtest/gtest.h>

namespace armtwin::testing {

/// Compares two matrices entry by entry to an absolute tolerance and, on
/// failure, prints both sides and the largest difference.
template <typename A, typename B>
::testing::AssertionResult CompareMatrices(const Eigen::MatrixBase<A>& actual,
                                           const Eigen::MatrixBase<B>& expected,
                                           double tolerance) {
  if (actual.rows() != expected.rows() || actual.cols() != expected.cols()) {
    return ::testing::AssertionFailure()
           << "size mismatch: " << actual.rows() << "x" << actual.cols() << " vs "
           << expected.rows() << "x" << expected.cols();
  }
  const double diff = (actual - expected).cwiseAbs().maxCoeff();
  if (!(diff <= tolerance)) {
    Eigen::IOFormat fmt(Eigen::FullPrecision, 0, ", ", "\n", "[", "]");
    return ::testing::AssertionFailure()
           << "max |difference| " << diff << " > tolerance " << tolerance
           << "\nactual:\n" << actual.format(fmt) << "\nexpected:\n" << expected.format(fmt);
  }
  return ::testing::AssertionSuccess();
}

/// Expects `fn` to throw std::invalid_argument whose message contains
/// `needle` (the key or value a message must name).
template <typename Fn>
void ExpectInvalid(Fn fn, const std::string& needle) {
  try {
    fn();
    ADD_FAILURE() << "no exception; expected one mentioning '" << needle << "'";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

/// The message of the std::invalid_argument that `f` throws; fails the
/// test and returns "" if `f` throws nothing.
inline std::string InvalidArgumentMessage(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  ADD_FAILURE() << "no std::invalid_argument thrown";
  return "";
}

/// True when `haystack` contains `needle`.
inline bool Contains(const std::string& haystack, const std::string& needle) {
  return haystack.find(needle) != std::string::npos;
}

/// Directory of the built executables (build/bin), from ARMTWIN_BIN_DIR.
inline std::string BinDir() {
  const char* dir = std::getenv("ARMTWIN_BIN_DIR");
  return dir != nullptr ? std::string(dir) : std::string("build/bin");
}

}  // namespace armtwin::testing
