// Exact geometric predicates: orient3d and insphere, with simulation of simplicity.
//
// Written from Shewchuk, "Adaptive precision floating-point arithmetic and fast robust
// geometric predicates" (DCG 18, 1997). Points are const double[3] (x, y, z).
//
//   orient3d(a, b, c, d) = det [ b - a ; c - a ; d - a ]   (rows)
//     > 0  d lies on the positive side of the plane a b c (right-hand rule: a b c counter-
//          clockwise seen from d), i.e. (a, b, c, d) is a positively oriented tet;
//     = 0  coplanar;  < 0 the other side.   (This is MINUS Shewchuk's orient3d.)
//
//   insphere(a, b, c, d, e) for positively oriented (a, b, c, d):
//     > 0  e strictly inside the circumsphere;  = 0 on it;  < 0 outside.
//     Value: -D,  D = det [ p - e , |p - e|^2 ]_{p = a,b,c,d}  (4x4)
//               = det [ x y z (x^2+y^2+z^2) 1 ]_{a..e}          (5x5, lifted points).
//
// Evaluation in stages; each returns as soon as the sign is certain:
//   A  floating-point determinant of the rounded differences with the a-priori bound
//      |error| <= B * permanent (Shewchuk's errboundA: 7 eps + 56 eps^2 for orient3d,
//      16 eps + 224 eps^2 for insphere, eps = 2^-53). Inline; almost every call ends here.
//      For insphere the permanent is bounded semi-statically, from the largest difference
//      per axis (insphere_filter_scalar), which needs a third of the operations; it is
//      evaluated two lanes at a time with SSE2 where available (bit-identical to the
//      scalar form, which stays as the reference).
//   B  the differences were exact (all two_diff tails zero, e.g. integer or grid input):
//      the determinant of those doubles in expansion arithmetic: exact, short expansions;
//      when they are all integers of magnitude <= 2^10 (lattice input), in 64-bit integers.
//   C  otherwise: the determinant of the original coordinates in expansion arithmetic
//      (orient3d: <= 96 terms, insphere: <= 5760), exact for every double input.
//   orient3d_exact / insphere_exact are stage C alone: the slow, obviously-exact twins.
//
// Simulation of simplicity (insphere_sos). Lift each point p_k to height
// w_k = |p_k|^2 + eps_k with symbolic eps_k > 0, eps_k >> eps_j whenever id_k > id_j.
// D is linear in the lift column, so expanding it along that column,
//   D(eps) = D + sum_k eps_k C_k,   C_k = (-1)^(k+1) orient3d(the other four, in order)
// (k = 1..5 for a..e; derivation in docs/tet_mesh.md). When D = 0 exactly, the sign of
// D(eps) is the sign of the first non-zero C_k taken by decreasing vertex id. For a
// non-flat tet (a, b, c, d), C_5 = orient3d(a,b,c,d) != 0, so the result is never 0: the
// triangulation built with it is the (unique) Delaunay triangulation of the perturbed
// lifted points, i.e. a regular triangulation with infinitesimal weights, whatever the
// insertion order. Positions are not perturbed: orient3d needs no perturbation, and the
// Bowyer-Watson cavity never produces a flat tet (see docs/tet_mesh.md, "Why no flat tets").
//
// Range: exactness assumes that no intermediate product underflows or overflows. That holds
// when every coordinate is 0 or has 2^-100 <= |c| <= 2^100 (degree-5 terms and their
// round-off stay far inside the normal range); Triangulation rejects other inputs. Beyond
// it (denormals, 1e300) expansion arithmetic is not exact and no double-only method is.
//
// Counters: with -DVSEG_PREDICATE_COUNTERS=ON (CMake option) every call and every filter
// failure is counted in predicate_counters() (relaxed atomics); otherwise they cost nothing.
#pragma once
#include <cmath>
#include <cstdint>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace vseg {

struct PredicateCounters {
  std::uint64_t orient3d_calls = 0, orient3d_exact = 0;  // exact = filter (stage A) failed
  std::uint64_t insphere_calls = 0, insphere_exact = 0;
  std::uint64_t insphere_zero = 0;  // exact zeros resolved by simulation of simplicity
};
PredicateCounters predicate_counters();
void reset_predicate_counters();
// true when the library was compiled with VSEG_PREDICATE_COUNTERS.
bool predicate_counters_enabled();

namespace detail {
double orient3d_adapt(const double* a, const double* b, const double* c, const double* d);
double insphere_adapt(const double* a, const double* b, const double* c, const double* d, const double* e);
void count_orient3d(bool exact);
void count_insphere(bool exact);
inline constexpr double kEps = 1.1102230246251565e-16;  // 2^-53
inline constexpr double kOrientBoundA = (7.0 + 56.0 * kEps) * kEps;
inline constexpr double kInsphereBoundA = (16.0 + 224.0 * kEps) * kEps;
// Stage A of insphere bounds the permanent from the largest difference per axis (see
// insphere_filter_scalar): kInsphereBoundA * 24 L mx my mz, with 1e-12 relative slack for
// the roundings of that product.
inline constexpr double kInsphereSemiStatic = kInsphereBoundA * 24.0 * (1.0 + 1e-12);
}  // namespace detail

// Sign-exact orient3d: the returned value has the sign of the exact determinant (its
// magnitude is an approximation).
inline double orient3d(const double* a, const double* b, const double* c, const double* d) {
  const double ux = b[0] - a[0], uy = b[1] - a[1], uz = b[2] - a[2];
  const double vx = c[0] - a[0], vy = c[1] - a[1], vz = c[2] - a[2];
  const double wx = d[0] - a[0], wy = d[1] - a[1], wz = d[2] - a[2];
  // Expansion along the z column: u_z (v x w)_z-minor + v_z (w x u) + w_z (u x v).
  const double vw1 = vx * wy, vw2 = vy * wx;
  const double wu1 = wx * uy, wu2 = wy * ux;
  const double uv1 = ux * vy, uv2 = uy * vx;
  const double det = uz * (vw1 - vw2) + vz * (wu1 - wu2) + wz * (uv1 - uv2);
  const double permanent = (std::fabs(vw1) + std::fabs(vw2)) * std::fabs(uz) +
                           (std::fabs(wu1) + std::fabs(wu2)) * std::fabs(vz) +
                           (std::fabs(uv1) + std::fabs(uv2)) * std::fabs(wz);
  const double bound = detail::kOrientBoundA * permanent;
  if (std::fabs(det) > bound) {  // one branch, nearly always taken (a two-sided test branched on the sign)
#ifdef VSEG_PREDICATE_COUNTERS
    detail::count_orient3d(false);
#endif
    return det;
  }
#ifdef VSEG_PREDICATE_COUNTERS
  detail::count_orient3d(true);
#endif
  return detail::orient3d_adapt(a, b, c, d);
}

namespace detail {

// Stage A of insphere: the determinant of the differences p - e and an error bound (a
// bound on kInsphereBoundA * permanent). The sign of det is certain when |det| > bound.
struct Filtered {
  double det, bound;
};

inline Filtered insphere_filter_scalar(const double* a, const double* b, const double* c, const double* d,
                                       const double* e) {
  const double ax = a[0] - e[0], ay = a[1] - e[1], az = a[2] - e[2];
  const double bx = b[0] - e[0], by = b[1] - e[1], bz = b[2] - e[2];
  const double cx = c[0] - e[0], cy = c[1] - e[1], cz = c[2] - e[2];
  const double dx = d[0] - e[0], dy = d[1] - e[1], dz = d[2] - e[2];
  // 2x2 minors of the x, y columns: m_pq = p_x q_y - q_x p_y.
  const double ab1 = ax * by, ab2 = bx * ay, ab = ab1 - ab2;
  const double ac1 = ax * cy, ac2 = cx * ay, ac = ac1 - ac2;
  const double ad1 = ax * dy, ad2 = dx * ay, ad = ad1 - ad2;
  const double bc1 = bx * cy, bc2 = cx * by, bc = bc1 - bc2;
  const double bd1 = bx * dy, bd2 = dx * by, bd = bd1 - bd2;
  const double cd1 = cx * dy, cd2 = dx * cy, cd = cd1 - cd2;
  // 3x3 minors M(p,q,r) = p_z m_qr - q_z m_pr + r_z m_pq.
  const double abc = az * bc - bz * ac + cz * ab;
  const double abd = az * bd - bz * ad + dz * ab;
  const double acd = az * cd - cz * ad + dz * ac;
  const double bcd = bz * cd - cz * bd + dz * bc;
  const double la = ax * ax + ay * ay + az * az;
  const double lb = bx * bx + by * by + bz * bz;
  const double lc = cx * cx + cy * cy + cz * cz;
  const double ld = dx * dx + dy * dy + dz * dz;
  // D expanded along the lift column, paired as (d, c) + (b, a).
  const double det = (ld * abc - lc * abd) + (lb * acd - la * bcd);
  // Error bound. Shewchuk's is kInsphereBoundA * permanent, the permanent being D's
  // expression with every product of absolute values (computed in floating point). Each of
  // its 24 products is |p_x q_y| * |r_z| * l_s, so with mx, my, mz the largest absolute
  // difference per axis and L = mx^2 + my^2 + mz^2 it is at most 24 L mx my mz; rounding
  // is monotone, so the computed permanent is at most that expression computed alike, and
  // 1e-12 of slack covers the few roundings of the product form. A semi-static bound: 20
  // operations instead of 60, and at most 24x looser; on ordinary input the filter fails
  // about as rarely with it as with the full permanent (paper/delaunay_measurements.md).
  const double mx = std::max(std::max(std::fabs(ax), std::fabs(bx)), std::max(std::fabs(cx), std::fabs(dx)));
  const double my = std::max(std::max(std::fabs(ay), std::fabs(by)), std::max(std::fabs(cy), std::fabs(dy)));
  const double mz = std::max(std::max(std::fabs(az), std::fabs(bz)), std::max(std::fabs(cz), std::fabs(dz)));
  const double L = (mx * mx + my * my) + mz * mz;
  return {det, kInsphereSemiStatic * (((L * mx) * my) * mz)};
}

#if defined(__SSE2__)
// The same computation two lanes at a time (rows a, b in one register, c, d in another).
// Every lane performs exactly the scalar operations above, in the same order, so det and
// bound are bit-identical to insphere_filter_scalar (tested); it only needs fewer
// instructions (the scalar form spills most of its 30-odd live values).
inline Filtered insphere_filter_sse2(const double* a, const double* b, const double* c, const double* d,
                                     const double* e) {
  auto swap = [](__m128d v) { return _mm_shuffle_pd(v, v, 1); };
  auto lo_minus_hi = [](__m128d v) { return _mm_cvtsd_f64(_mm_sub_sd(v, _mm_unpackhi_pd(v, v))); };
  const __m128d sign = _mm_set1_pd(-0.0);
  auto abs = [&](__m128d v) { return _mm_andnot_pd(sign, v); };
  const __m128d ex = _mm_set1_pd(e[0]), ey = _mm_set1_pd(e[1]), ez = _mm_set1_pd(e[2]);
  const __m128d X1 = _mm_sub_pd(_mm_set_pd(b[0], a[0]), ex), X2 = _mm_sub_pd(_mm_set_pd(d[0], c[0]), ex);
  const __m128d Y1 = _mm_sub_pd(_mm_set_pd(b[1], a[1]), ey), Y2 = _mm_sub_pd(_mm_set_pd(d[1], c[1]), ey);
  const __m128d Z1 = _mm_sub_pd(_mm_set_pd(b[2], a[2]), ez), Z2 = _mm_sub_pd(_mm_set_pd(d[2], c[2]), ez);
  // Products of the 2x2 minors, as (lane 0, lane 1):
  const __m128d Pab = _mm_mul_pd(X1, swap(Y1));        // (ab1, ab2)
  const __m128d Pcd = _mm_mul_pd(X2, swap(Y2));        // (cd1, cd2)
  const __m128d Q1 = _mm_mul_pd(X1, Y2);               // (ac1, bd1)
  const __m128d Q2 = _mm_mul_pd(X2, Y1);               // (ac2, bd2)
  const __m128d R1 = _mm_mul_pd(X1, swap(Y2));         // (ad1, bc1)
  const __m128d R2 = _mm_mul_pd(swap(X2), Y1);         // (ad2, bc2)
  const __m128d ab = _mm_set1_pd(lo_minus_hi(Pab)), cd = _mm_set1_pd(lo_minus_hi(Pcd));
  const __m128d ACBD = _mm_sub_pd(Q1, Q2);             // (ac, bd)
  const __m128d ADBC = _mm_sub_pd(R1, R2);             // (ad, bc)
  const __m128d az = _mm_unpacklo_pd(Z1, Z1), bz = _mm_unpackhi_pd(Z1, Z1);
  const __m128d cz = _mm_unpacklo_pd(Z2, Z2), dz = _mm_unpackhi_pd(Z2, Z2);
  // (abc, abd) = (az (bc, bd) - bz (ac, ad)) + (cz, dz) ab
  const __m128d M1 = _mm_add_pd(_mm_sub_pd(_mm_mul_pd(az, _mm_unpackhi_pd(ADBC, ACBD)),
                                           _mm_mul_pd(bz, _mm_unpacklo_pd(ACBD, ADBC))),
                                _mm_mul_pd(Z2, ab));
  // (acd, bcd) = ((az, bz) cd - cz (ad, bd)) + dz (ac, bc)
  const __m128d M2 = _mm_add_pd(_mm_sub_pd(_mm_mul_pd(Z1, cd), _mm_mul_pd(cz, _mm_move_sd(ACBD, ADBC))),
                                _mm_mul_pd(dz, _mm_move_sd(ADBC, ACBD)));
  const __m128d L1 = _mm_add_pd(_mm_add_pd(_mm_mul_pd(X1, X1), _mm_mul_pd(Y1, Y1)), _mm_mul_pd(Z1, Z1));  // (la, lb)
  const __m128d L2 = _mm_add_pd(_mm_add_pd(_mm_mul_pd(X2, X2), _mm_mul_pd(Y2, Y2)), _mm_mul_pd(Z2, Z2));  // (lc, ld)
  const double det = lo_minus_hi(_mm_mul_pd(swap(L2), M1)) + lo_minus_hi(_mm_mul_pd(swap(L1), M2));
  // The bound of insphere_filter_scalar.
  const __m128d MX = _mm_max_pd(abs(X1), abs(X2)), MY = _mm_max_pd(abs(Y1), abs(Y2)), MZ = _mm_max_pd(abs(Z1), abs(Z2));
  const double mx = _mm_cvtsd_f64(_mm_max_sd(MX, _mm_unpackhi_pd(MX, MX)));
  const double my = _mm_cvtsd_f64(_mm_max_sd(MY, _mm_unpackhi_pd(MY, MY)));
  const double mz = _mm_cvtsd_f64(_mm_max_sd(MZ, _mm_unpackhi_pd(MZ, MZ)));
  const double L = (mx * mx + my * my) + mz * mz;
  return {det, kInsphereSemiStatic * (((L * mx) * my) * mz)};
}
#endif

}  // namespace detail

namespace detail {
// Stage A of insphere, counted: true when the filter settles the sign (det is then D).
inline bool insphere_stage_a(const double* a, const double* b, const double* c, const double* d, const double* e,
                             double& det) {
#if defined(__SSE2__)
  const Filtered f = insphere_filter_sse2(a, b, c, d, e);
#else
  const Filtered f = insphere_filter_scalar(a, b, c, d, e);
#endif
  const bool certain = std::fabs(f.det) > f.bound;  // (not det > bound || -det > bound: that branches on the sign)
#ifdef VSEG_PREDICATE_COUNTERS
  count_insphere(!certain);
#endif
  det = f.det;
  return certain;
}
}  // namespace detail

// Sign-exact insphere (see the header comment for the sign convention).
inline double insphere(const double* a, const double* b, const double* c, const double* d, const double* e) {
  double det;
  if (detail::insphere_stage_a(a, b, c, d, e, det)) return -det;
  return detail::insphere_adapt(a, b, c, d, e);
}

namespace detail {
// Stages B and C of insphere_sos. Lattice input (small-integer differences) is settled by one
// 64-bit evaluation whose minors also give the perturbed sign (no further orient3d calls);
// anything else takes insphere_adapt's other stages, then insphere_sos_zero on an exact zero.
int insphere_sos_adapt(const double* a, const double* b, const double* c, const double* d, const double* e,
                       const std::uint32_t* ids);
}  // namespace detail

// insphere with simulation of simplicity by vertex id (ids distinct). Returns +1 or -1,
// and 0 only if all five points are coplanar (never for a non-flat tet a b c d).
inline int insphere_sos(const double* a, const double* b, const double* c, const double* d, const double* e,
                        std::uint32_t ia, std::uint32_t ib, std::uint32_t ic, std::uint32_t id, std::uint32_t ie) {
  double det;
  if (detail::insphere_stage_a(a, b, c, d, e, det)) return det < 0 ? 1 : -1;  // insphere = -det
  const std::uint32_t ids[5] = {ia, ib, ic, id, ie};
  return detail::insphere_sos_adapt(a, b, c, d, e, ids);
}

// The perturbed sign when insphere(a,b,c,d,e) is known to be exactly 0.
int insphere_sos_zero(const double* a, const double* b, const double* c, const double* d, const double* e,
                      std::uint32_t ia, std::uint32_t ib, std::uint32_t ic, std::uint32_t id, std::uint32_t ie);

// The stage-C-only twins (slow, exact from the original coordinates). Return -1, 0, +1.
int orient3d_exact(const double* a, const double* b, const double* c, const double* d);
int insphere_exact(const double* a, const double* b, const double* c, const double* d, const double* e);

// Exact collinearity of three points (all three 2-D projections have zero orient2d).
bool collinear_exact(const double* a, const double* b, const double* c);

inline int sign_of(double v) { return (v > 0) - (v < 0); }

// True iff c is 0 or 2^-100 <= |c| <= 2^100: the range in which the predicates are exact.
inline bool coordinate_in_exact_range(double c) {
  const double a = std::fabs(c);
  return a == 0 || (a >= 0x1p-100 && a <= 0x1p100);
}

}  // namespace vseg
