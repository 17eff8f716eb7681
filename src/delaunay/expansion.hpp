// Floating-point expansion arithmetic (Shewchuk, "Adaptive precision floating-point
// arithmetic and fast robust geometric predicates", DCG 18, 1997), written from the paper.
//
// An expansion e[0..n) is an unevaluated sum of doubles e[0] + ... + e[n-1] whose terms
// are non-overlapping and sorted by increasing magnitude; its value is exact, its sign is
// the sign of its largest term e[n-1]. Zero is the length-1 expansion {0}.
//
// Error-free transformations (exact under IEEE 754 double, round to nearest even, and
// no contraction into fused multiply-add: the build uses -ffp-contract=off):
//   two_sum(a, b)      -> (x, y): x = fl(a + b), x + y = a + b exactly        [paper Thm 7]
//   fast_two_sum(a, b) -> same, needs |a| >= |b|                                [Thm 6]
//   two_diff(a, b)     -> (x, y): x = fl(a - b), x + y = a - b exactly
//   split(a)           -> (hi, lo): a = hi + lo, each fits in 26 bits (Dekker) [Thm 17]
//   two_product(a, b)  -> (x, y): x = fl(a * b), x + y = a * b exactly         [Thm 18]
// Expansion operations (zero elimination: zero terms are dropped):
//   expansion_sum(e, f)   -> h, |h| <= |e| + |f| terms                         [Thm 13]
//   scale_expansion(e, b) -> h = e * b, |h| <= 2|e| terms                      [Thm 19]
//   expansion_product(e, f) -> e * f as a sum of scaled copies of e, <= 2|e||f| terms
// Buffers are supplied by the caller (sizes are the bounds above); none of these allocate.
#pragma once
#include <cmath>

namespace vseg::expansion {

inline void two_sum(double a, double b, double& x, double& y) {
  x = a + b;
  double bv = x - a;
  double av = x - bv;
  y = (a - av) + (b - bv);
}

inline void fast_two_sum(double a, double b, double& x, double& y) {
  x = a + b;
  y = b - (x - a);
}

inline void two_diff(double a, double b, double& x, double& y) {
  x = a - b;
  double bv = a - x;
  double av = x + bv;
  y = (a - av) + (bv - b);
}

// Dekker's split with the splitter 2^ceil(53/2) + 1 = 2^27 + 1.
inline void split(double a, double& hi, double& lo) {
  constexpr double splitter = 134217729.0;
  double c = splitter * a;
  double abig = c - a;
  hi = c - abig;
  lo = a - hi;
}

// x + y = a * b exactly, given the split of b (b = bhi + blo).
inline void two_product_presplit(double a, double b, double bhi, double blo, double& x, double& y) {
  x = a * b;
  double ahi, alo;
  split(a, ahi, alo);
  double err1 = x - ahi * bhi;
  double err2 = err1 - alo * bhi;
  double err3 = err2 - ahi * blo;
  y = alo * blo - err3;
}

inline void two_product(double a, double b, double& x, double& y) {
  double bhi, blo;
  split(b, bhi, blo);
  two_product_presplit(a, b, bhi, blo, x, y);
}

// h = e + f. h must hold elen + flen terms. Returns the length of h (>= 1).
int expansion_sum(int elen, const double* e, int flen, const double* f, double* h);
// h = e * b. h must hold 2 * elen terms. Returns the length of h (>= 1).
int scale_expansion(int elen, const double* e, double b, double* h);
// h = e * f. h must hold 2 * elen * flen terms; work must hold 4 * elen * flen terms.
int expansion_product(int elen, const double* e, int flen, const double* f, double* h, double* work);
// h = -e (in place allowed).
inline void negate(int elen, double* e) {
  for (int i = 0; i < elen; ++i) e[i] = -e[i];
}
// Sum of the terms: an approximation of the value (its sign is not guaranteed; use sign()).
inline double estimate(int elen, const double* e) {
  double s = 0;
  for (int i = 0; i < elen; ++i) s += e[i];
  return s;
}
// The exact sign of the expansion: the sign of its largest (last) term.
inline int sign(int elen, const double* e) {
  double top = e[elen - 1];
  return (top > 0) - (top < 0);
}

// The 2x2 minor a*d - b*c as an expansion of at most 4 terms in h. Returns the length.
int two_by_two(double a, double d, double b, double c, double* h);

}  // namespace vseg::expansion
