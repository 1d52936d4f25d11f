/*
 * Doubles as text the way armtwin's CSV files write them (util::FormatDouble,
 * that is C++'s std::to_chars(first, last, value)), in C: the shortest text
 * that reads back to the same bits, so a C client's state file can be
 * compared byte for byte with arm_sim's.
 */
#ifndef ARMTWIN_TESTS_INTEROP_SHORTEST_DOUBLE_H
#define ARMTWIN_TESTS_INTEROP_SHORTEST_DOUBLE_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/// Room for any FormatShortestDouble output and its terminating zero.
enum { kShortestDoubleSize = 32 };

/// Writes `value` as std::to_chars(value) does: the fewest significant
/// digits that parse back to `value` exactly (the nearest such digits when
/// several do), in fixed notation ("0.001", "123.5", "-0") or scientific
/// ("1e-05", "1.2345e+20"), whichever is shorter, fixed on a tie. NaN and
/// infinities as "nan", "-nan", "inf", "-inf".
/// @param out at least kShortestDoubleSize characters.
/// @return the length written (without the terminating zero).
size_t FormatShortestDouble(double value, char* out);

#ifdef __cplusplus
}
#endif

#endif
