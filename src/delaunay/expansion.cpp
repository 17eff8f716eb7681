// Expansion sums and products (Shewchuk 1997, section 2), with zero elimination.
#include "delaunay/expansion.hpp"

#include <algorithm>

namespace vseg::expansion {

// FAST-EXPANSION-SUM [paper Thm 13]: merge the terms of e and f by increasing magnitude
// into g, then sweep Q_i = g_0 + ... + g_i with one error-free addition per term; the
// round-off of each addition is a term of h. Needs round-to-even and non-overlapping
// inputs, which every expansion built in this file satisfies.
int expansion_sum(int elen, const double* e, int flen, const double* f, double* h) {
  int i = 0, j = 0, n = 0;
  auto take = [&]() -> double {
    if (j >= flen || (i < elen && std::fabs(e[i]) < std::fabs(f[j]))) return e[i++];
    return f[j++];
  };
  const int total = elen + flen;
  double q = take();
  if (total >= 2) {
    double g = take(), err;
    fast_two_sum(g, q, q, err);  // |g| >= |q|: g is the larger of the first two terms
    if (err != 0) h[n++] = err;
    for (int k = 2; k < total; ++k) {
      g = take();
      two_sum(q, g, q, err);
      if (err != 0) h[n++] = err;
    }
  }
  if (q != 0 || n == 0) h[n++] = q;
  return n;
}

// SCALE-EXPANSION [paper Thm 19]: each term e_i * b = T + t exactly; t and T are folded
// into the running sum Q with one two_sum and one fast_two_sum.
int scale_expansion(int elen, const double* e, double b, double* h) {
  double bhi, blo;
  split(b, bhi, blo);
  int n = 0;
  double q, err;
  two_product_presplit(e[0], b, bhi, blo, q, err);
  if (err != 0) h[n++] = err;
  for (int i = 1; i < elen; ++i) {
    double big, small, sum;
    two_product_presplit(e[i], b, bhi, blo, big, small);
    two_sum(q, small, sum, err);
    if (err != 0) h[n++] = err;
    fast_two_sum(big, sum, q, err);
    if (err != 0) h[n++] = err;
  }
  if (q != 0 || n == 0) h[n++] = q;
  return n;
}

// e * f = sum_j e * f_j: scale e by each term of f and accumulate. work holds the scaled
// copy (2 elen) and the ping-pong accumulator (2 elen flen).
int expansion_product(int elen, const double* e, int flen, const double* f, double* h, double* work) {
  double* scaled = work;
  double* other = work + 2 * elen;
  double* acc = h;
  int acclen = scale_expansion(elen, e, f[0], acc);
  for (int j = 1; j < flen; ++j) {
    int slen = scale_expansion(elen, e, f[j], scaled);
    int len = expansion_sum(acclen, acc, slen, scaled, other);
    std::swap(acc, other);
    acclen = len;
  }
  if (acc != h) std::copy(acc, acc + acclen, h);
  return acclen;
}

int two_by_two(double a, double d, double b, double c, double* h) {
  double p[2], q[2];
  two_product(a, d, p[1], p[0]);
  two_product(b, c, q[1], q[0]);
  q[0] = -q[0];
  q[1] = -q[1];
  // Drop zero low terms so expansion_sum sees no spurious zeros.
  int plen = 2, qlen = 2;
  const double* pp = p;
  const double* qq = q;
  if (p[0] == 0) { pp = p + 1; plen = 1; }
  if (q[0] == 0) { qq = q + 1; qlen = 1; }
  return expansion_sum(plen, pp, qlen, qq, h);
}

}  // namespace vseg::expansion
