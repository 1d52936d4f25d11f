#include "shortest_double.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Significant digits a double may need to read back exactly. */
enum { kMaxDigits = 17 };

static uint64_t PowerOfTen(int n) {
  uint64_t p = 1;
  while (n-- > 0) p *= 10;
  return p;
}

/* Whether digits * 10^exponent (digits of `count` figures) reads back as
 * `magnitude`. */
static int ReadsBack(uint64_t digits, int exponent, double magnitude) {
  char text[48];
  snprintf(text, sizeof text, "%llue%d", (unsigned long long)digits, exponent);
  return strtod(text, NULL) == magnitude;
}

/* The shortest digits of `magnitude` (> 0, finite): *digits holds *count
 * figures, the value being digits[0].digits[1..] x 10^*exponent.
 *
 * For each length the correctly rounded digits are the nearest, so they
 * are tried first; when they do not read back, the digits one unit in the
 * last place on the value's other side still may: below a power of two
 * the doubles are twice as dense, and the interval that reads back to the
 * value is narrower on that side than on the other. */
static void ShortestDigits(double magnitude, uint64_t* digits, int* count, int* exponent) {
  for (int n = 1; n <= kMaxDigits; ++n) {
    char text[48];
    snprintf(text, sizeof text, "%.*e", n - 1, magnitude);
    /* text is "d.ddde[+-]xx": gather the figures and the exponent. */
    uint64_t m = 0;
    const char* p = text;
    for (; *p != 'e'; ++p) {
      if (*p != '.') m = m * 10 + (uint64_t)(*p - '0');
    }
    const int e = atoi(p + 1);
    const int scale = e - (n - 1); /* value = m x 10^scale */
    if (ReadsBack(m, scale, magnitude)) {
      *digits = m, *count = n, *exponent = e;
      return;
    }
    const double rounded = strtod(text, NULL);
    uint64_t other = rounded < magnitude ? m + 1 : m - 1;
    int other_e = e;
    if (other == PowerOfTen(n)) {
      other = PowerOfTen(n - 1), other_e = e + 1;
    } else if (n > 1 && other < PowerOfTen(n - 1)) {
      other = PowerOfTen(n) - 1, other_e = e - 1;
    } else if (other == 0) {
      continue;
    }
    if (ReadsBack(other, other_e - (n - 1), magnitude)) {
      *digits = other, *count = n, *exponent = other_e;
      return;
    }
  }
  /* Unreachable: 17 significant digits always read back. */
  *digits = 0, *count = 1, *exponent = 0;
}

size_t FormatShortestDouble(double value, char* out) {
  char* p = out;
  if (signbit(value)) *p++ = '-';
  if (isnan(value)) return (size_t)(stpcpy(p, "nan") - out);
  if (isinf(value)) return (size_t)(stpcpy(p, "inf") - out);
  const double magnitude = fabs(value);
  if (magnitude == 0.0) return (size_t)(stpcpy(p, "0") - out);

  uint64_t digits = 0;
  int n = 0, e = 0;
  ShortestDigits(magnitude, &digits, &n, &e);
  char figures[kMaxDigits + 1];
  snprintf(figures, sizeof figures, "%llu", (unsigned long long)digits);

  const int exponent_digits = abs(e) >= 100 ? 3 : 2;
  const int scientific_length = n + (n > 1 ? 1 : 0) + 2 + exponent_digits;
  const int fixed_length = e >= n - 1 ? e + 1 : (e >= 0 ? n + 1 : n + 1 - e);
  if (fixed_length <= scientific_length) {
    if (e >= n - 1) {
      /* An integer: std::to_chars prints its exact digits, which past 2^53
       * may differ from the shortest ones padded with zeros. */
      p += sprintf(p, "%.0f", magnitude);
    } else if (e >= 0) {
      memcpy(p, figures, (size_t)e + 1), p += e + 1;
      *p++ = '.';
      p = stpcpy(p, figures + e + 1);
    } else {
      *p++ = '0', *p++ = '.';
      for (int i = 0; i < -e - 1; ++i) *p++ = '0';
      p = stpcpy(p, figures);
    }
  } else {
    *p++ = figures[0];
    if (n > 1) {
      *p++ = '.';
      p = stpcpy(p, figures + 1);
    }
    p += sprintf(p, "e%c%0*d", e < 0 ? '-' : '+', exponent_digits, abs(e));
  }
  *p = '\0';
  return (size_t)(p - out);
}
