// Lab 01: orient3d and insphere, naive, exact and filtered (labs/01-predicates/README.md).
//
// Points are const double[3]. Sign conventions are the engine's (delaunay/predicates.hpp):
//   orient3d(a, b, c, d) = det [ b - a ; c - a ; d - a ]  (rows)
//       > 0: (a, b, c, d) is a positively oriented tet (d above a b c, right-hand rule).
//   insphere(a, b, c, d, e) = -det [ p - e , |p - e|^2 ]_{p = a, b, c, d}  (4 x 4)
//       for positively oriented (a, b, c, d): > 0 e inside the circumsphere, < 0 outside.
// Legend: eps = 2^-53 (half an ulp of 1), the permanent of a determinant is the same
// expression with every product replaced by the product of absolute values.
#pragma once
#include <cstdint>

namespace lab01 {

// Step 1: the textbook formulas in double precision (values, not just signs).
double orient3d_naive(const double* a, const double* b, const double* c, const double* d);
double insphere_naive(const double* a, const double* b, const double* c, const double* d, const double* e);

// Steps 3, 4: the exact sign (-1, 0, +1) for every double input in the predicates' range
// (|c| = 0 or 2^-100 <= |c| <= 2^100), computed from the ORIGINAL coordinates in expansion
// arithmetic (vseg::expansion, delaunay/expansion.hpp): no rounding anywhere.
int orient3d_exact(const double* a, const double* b, const double* c, const double* d);
int insphere_exact(const double* a, const double* b, const double* c, const double* d, const double* e);

// Step 5: the floating-point value with an a-priori error bound; the exact twin only when the
// bound cannot certify the sign. Same signs as the exact versions, always.
struct FilterStats {
  std::uint64_t calls = 0;  // calls
  std::uint64_t exact = 0;  // calls the filter could not settle (exact fallback)
};
int orient3d_filtered(const double* a, const double* b, const double* c, const double* d, FilterStats* stats = nullptr);
int insphere_filtered(const double* a, const double* b, const double* c, const double* d, const double* e,
                      FilterStats* stats = nullptr);

}  // namespace lab01
