// Lab 01, your file: write the bodies (labs/01-predicates/README.md explains each step).
// Allowed: <cmath>, and the error-free transformations and expansion operations of
// delaunay/expansion.hpp (vseg::expansion::two_product, two_diff, expansion_sum,
// scale_expansion, expansion_product, sign). Not allowed: the engine's predicates.
#include <cmath>
#include <vector>

#include "common/lab.hpp"
#include "delaunay/expansion.hpp"
#include "lab.hpp"

namespace lab01 {

// det [ b - a ; c - a ; d - a ]: nine differences, then the 3 x 3 determinant.
double orient3d_naive(const double* a, const double* b, const double* c, const double* d) {
  (void)a, (void)b, (void)c, (void)d;
  throw lab::NotImplemented("orient3d_naive");
}

// -det [ p - e , |p - e|^2 ]: twelve differences, four lifts, the 4 x 4 determinant expanded
// along the lift column (four 3 x 3 minors).
double insphere_naive(const double* a, const double* b, const double* c, const double* d, const double* e) {
  (void)a, (void)b, (void)c, (void)d, (void)e;
  throw lab::NotImplemented("insphere_naive");
}

// Hint: expand along the column of ones of det [x y z 1]_{a,b,c,d} = -orient3d:
//   orient3d = det3(b,c,d) - det3(a,c,d) + det3(a,b,d) - det3(a,b,c),
// det3(p,q,r) the 3 x 3 determinant of the coordinates. Each 2 x 2 minor is exact with
// two_product (2 terms each), each 3 x 3 minor a scaled sum (<= 24 terms): <= 96 terms.
int orient3d_exact(const double* a, const double* b, const double* c, const double* d) {
  (void)a, (void)b, (void)c, (void)d;
  throw lab::NotImplemented("orient3d_exact");
}

// Hint: insphere = -det [x y z w 1] (5 x 5, w = x^2 + y^2 + z^2). Expand along the w column:
//   insphere = -w_a O(b,c,d,e) + w_b O(a,c,d,e) - w_c O(a,b,d,e) + w_d O(a,b,c,e) - w_e O(a,b,c,d)
// with O the exact orient3d expansion of the previous step (not only its sign) and w_p exact
// (three two_products summed). expansion_product multiplies two expansions.
int insphere_exact(const double* a, const double* b, const double* c, const double* d, const double* e) {
  (void)a, (void)b, (void)c, (void)d, (void)e;
  throw lab::NotImplemented("insphere_exact");
}

// Stage A: det as in orient3d_naive and bound = (7 + 56 eps) eps * permanent; the sign of det
// when |det| > bound, else orient3d_exact. Count both in *stats when given.
int orient3d_filtered(const double* a, const double* b, const double* c, const double* d, FilterStats* stats) {
  (void)a, (void)b, (void)c, (void)d, (void)stats;
  throw lab::NotImplemented("orient3d_filtered");
}

// Stage A: bound = (16 + 224 eps) eps * permanent of the 4 x 4 form, else insphere_exact.
int insphere_filtered(const double* a, const double* b, const double* c, const double* d, const double* e,
                      FilterStats* stats) {
  (void)a, (void)b, (void)c, (void)d, (void)e, (void)stats;
  throw lab::NotImplemented("insphere_filtered");
}

}  // namespace lab01
