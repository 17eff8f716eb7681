// Element quality measures, histograms and summaries; conventions in quality.hpp.
//
// Outward area normals of a positively oriented tet (N_k opposite corner k, |N_k| = 2 area):
//   N0 = (p2-p1) x (p3-p1),  N1 = (p3-p0) x (p2-p0),  N2 = (p1-p0) x (p3-p0),
//   N3 = (p2-p0) x (p1-p0),  with N0 + N1 + N2 + N3 = 0.
// The dihedral angle at the edge shared by faces k and l is pi minus the angle between N_k
// and N_l:  theta = atan2(|N_k x N_l|, -N_k . N_l)  (atan2 keeps full accuracy near 0 and
// 180 degrees, where acos of a normalised dot product loses half the digits). For a
// negatively oriented tet every N_k flips sign, which leaves theta unchanged.
//
// Radius ratio: with a = p1-p0, b = p2-p0, c = p3-p0, D = a . (b x c) = 6V,
//   circumcentre - p0 = n / (2D),  n = |a|^2 (b x c) + |b|^2 (c x a) + |c|^2 (a x b),
//   R = |n| / (2|D|),  r_in = 3|V| / S = |D| / (2S)  (S = total face area), so
//   rho = 3 r_in / R = 3 D^2 / (S |n|).
#include "delaunay/quality.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>
#include <utility>

#include "core/error.hpp"

namespace vseg {

namespace {

constexpr double RAD2DEG = 180.0 / std::numbers::pi;

// Outward (for V > 0) area normals, N_k opposite corner k.
std::array<Vec3, 4> face_normals(Vec3 p0, Vec3 p1, Vec3 p2, Vec3 p3) {
  return {cross(p2 - p1, p3 - p1), cross(p3 - p0, p2 - p0), cross(p1 - p0, p3 - p0),
          cross(p2 - p0, p1 - p0)};
}

// Edge e = (EDGE_I[e], EDGE_J[e]) is shared by the faces opposite FACE_K[e] and FACE_L[e].
constexpr int EDGE_I[6] = {0, 0, 0, 1, 1, 2};
constexpr int EDGE_J[6] = {1, 2, 3, 2, 3, 3};
constexpr int FACE_K[6] = {2, 1, 1, 0, 0, 0};
constexpr int FACE_L[6] = {3, 3, 2, 3, 2, 1};

double angle_between_deg(Vec3 u, Vec3 v) { return std::atan2(norm(cross(u, v)), dot(u, v)) * RAD2DEG; }

void check_index(std::uint32_t v, std::size_t n, const char* what, std::size_t elem) {
  if (v >= n)
    throw Error(std::string(what) + ": element " + std::to_string(elem) + " references point " +
                std::to_string(v) + " but the mesh has " + std::to_string(n) + " points");
}

}  // namespace

double tet_signed_volume(Vec3 p0, Vec3 p1, Vec3 p2, Vec3 p3) {
  return dot(cross(p1 - p0, p2 - p0), p3 - p0) / 6.0;
}

std::array<double, 6> tet_dihedral_angles(Vec3 p0, Vec3 p1, Vec3 p2, Vec3 p3) {
  std::array<Vec3, 4> n = face_normals(p0, p1, p2, p3);
  std::array<double, 6> out;
  for (int e = 0; e < 6; ++e) {
    Vec3 nk = n[FACE_K[e]], nl = n[FACE_L[e]];
    // A zero-area face has no normal: report 0 (atan2(0, -0) would give 180).
    bool flat_face = norm2(nk) == 0 || norm2(nl) == 0;
    out[e] = flat_face ? 0.0 : std::atan2(norm(cross(nk, nl)), -dot(nk, nl)) * RAD2DEG;
  }
  return out;
}

std::array<double, 4> tet_solid_angles(Vec3 p0, Vec3 p1, Vec3 p2, Vec3 p3) {
  Vec3 p[4] = {p0, p1, p2, p3};
  std::array<double, 4> out;
  for (int i = 0; i < 4; ++i) {
    Vec3 a = p[(i + 1) % 4] - p[i], b = p[(i + 2) % 4] - p[i], c = p[(i + 3) % 4] - p[i];
    double la = norm(a), lb = norm(b), lc = norm(c);
    double num = std::abs(dot(a, cross(b, c)));
    double den = la * lb * lc + dot(a, b) * lc + dot(a, c) * lb + dot(b, c) * la;
    out[i] = 2.0 * std::atan2(num, den);
  }
  return out;
}

double tet_circumradius(Vec3 p0, Vec3 p1, Vec3 p2, Vec3 p3) {
  Vec3 a = p1 - p0, b = p2 - p0, c = p3 - p0;
  double d = dot(a, cross(b, c));
  Vec3 n = norm2(a) * cross(b, c) + norm2(b) * cross(c, a) + norm2(c) * cross(a, b);
  if (d == 0) return std::numeric_limits<double>::infinity();
  return norm(n) / (2.0 * std::abs(d));
}

double tet_inradius(Vec3 p0, Vec3 p1, Vec3 p2, Vec3 p3) {
  std::array<Vec3, 4> n = face_normals(p0, p1, p2, p3);
  double s = 0.5 * (norm(n[0]) + norm(n[1]) + norm(n[2]) + norm(n[3]));
  double v = std::abs(tet_signed_volume(p0, p1, p2, p3));
  return s > 0 ? 3.0 * v / s : 0.0;
}

double tet_radius_ratio(Vec3 p0, Vec3 p1, Vec3 p2, Vec3 p3) {
  Vec3 a = p1 - p0, b = p2 - p0, c = p3 - p0;
  Vec3 bc = cross(b, c), ca = cross(c, a), ab = cross(a, b);
  double d = dot(a, bc);
  Vec3 n = norm2(a) * bc + norm2(b) * ca + norm2(c) * ab;
  std::array<Vec3, 4> f = face_normals(p0, p1, p2, p3);
  double s = 0.5 * (norm(f[0]) + norm(f[1]) + norm(f[2]) + norm(f[3]));
  double den = s * norm(n);
  if (d == 0 || !(den > 0)) return 0.0;
  return std::min(1.0, 3.0 * d * d / den);
}

double tet_edge_ratio(Vec3 p0, Vec3 p1, Vec3 p2, Vec3 p3) {
  Vec3 p[4] = {p0, p1, p2, p3};
  double lo = std::numeric_limits<double>::infinity(), hi = 0;
  for (int e = 0; e < 6; ++e) {
    double l2 = norm2(p[EDGE_J[e]] - p[EDGE_I[e]]);
    lo = std::min(lo, l2);
    hi = std::max(hi, l2);
  }
  return hi > 0 ? std::sqrt(lo / hi) : 0.0;
}

TetQuality tet_quality(Vec3 p0, Vec3 p1, Vec3 p2, Vec3 p3) {
  TetQuality q;
  q.volume = tet_signed_volume(p0, p1, p2, p3);
  std::array<double, 6> d = tet_dihedral_angles(p0, p1, p2, p3);
  q.min_dihedral = *std::min_element(d.begin(), d.end());
  q.max_dihedral = *std::max_element(d.begin(), d.end());
  q.radius_ratio = tet_radius_ratio(p0, p1, p2, p3);
  q.edge_ratio = tet_edge_ratio(p0, p1, p2, p3);
  return q;
}

std::array<double, 3> triangle_angles(Vec3 a, Vec3 b, Vec3 c) {
  return {angle_between_deg(b - a, c - a), angle_between_deg(c - b, a - b),
          angle_between_deg(a - c, b - c)};
}

double triangle_min_angle(Vec3 a, Vec3 b, Vec3 c) {
  std::array<double, 3> t = triangle_angles(a, b, c);
  return std::min({t[0], t[1], t[2]});
}

// ---- meshes ------------------------------------------------------------------------------

TetMeshQuality tet_mesh_quality(const TetMesh& mesh) {
  const std::size_t nt = mesh.num_tets(), np = mesh.num_points();
  for (std::size_t t = 0; t < nt; ++t)
    for (int i = 0; i < 4; ++i) check_index(mesh.tet[4 * t + i], np, "tet_mesh_quality", t);
  TetMeshQuality q;
  q.volume.resize(nt);
  q.min_dihedral.resize(nt);
  q.max_dihedral.resize(nt);
  q.radius_ratio.resize(nt);
  q.edge_ratio.resize(nt);
  q.dihedral.resize(6 * nt);
  const Points& p = mesh.points;
#pragma omp parallel for schedule(static)
  for (std::size_t t = 0; t < nt; ++t) {
    const std::uint32_t* v = &mesh.tet[4 * t];
    Vec3 p0 = p[v[0]], p1 = p[v[1]], p2 = p[v[2]], p3 = p[v[3]];
    std::array<double, 6> d = tet_dihedral_angles(p0, p1, p2, p3);
    std::copy(d.begin(), d.end(), q.dihedral.begin() + std::ptrdiff_t(6 * t));
    q.min_dihedral[t] = *std::min_element(d.begin(), d.end());
    q.max_dihedral[t] = *std::max_element(d.begin(), d.end());
    q.volume[t] = tet_signed_volume(p0, p1, p2, p3);
    q.radius_ratio[t] = tet_radius_ratio(p0, p1, p2, p3);
    q.edge_ratio[t] = tet_edge_ratio(p0, p1, p2, p3);
  }
  return q;
}

void add_quality_fields(TetMesh& mesh, const TetMeshQuality& q) {
  auto put = [&](const char* name, const std::vector<double>& values) {
    for (ScalarField& f : mesh.cell_scalars)
      if (f.name == name) {
        f.values = values;
        return;
      }
    mesh.cell_scalars.push_back({name, values});
  };
  put("volume", q.volume);
  put("min_dihedral", q.min_dihedral);
  put("max_dihedral", q.max_dihedral);
  put("radius_ratio", q.radius_ratio);
  put("edge_ratio", q.edge_ratio);
}

void add_quality_fields(TetMesh& mesh) { add_quality_fields(mesh, tet_mesh_quality(mesh)); }

std::vector<double> tri_mesh_angles(const TriMesh& mesh) {
  const std::size_t nf = mesh.num_faces(), np = mesh.num_points();
  for (std::size_t f = 0; f < nf; ++f)
    for (int i = 0; i < 3; ++i) check_index(mesh.tri[3 * f + i], np, "tri_mesh_angles", f);
  std::vector<double> out(3 * nf);
  const Points& p = mesh.points;
#pragma omp parallel for schedule(static)
  for (std::size_t f = 0; f < nf; ++f) {
    const std::uint32_t* v = &mesh.tri[3 * f];
    std::array<double, 3> a = triangle_angles(p[v[0]], p[v[1]], p[v[2]]);
    out[3 * f] = a[0];
    out[3 * f + 1] = a[1];
    out[3 * f + 2] = a[2];
  }
  return out;
}

std::vector<double> tri_mesh_min_angles(const TriMesh& mesh) {
  std::vector<double> a = tri_mesh_angles(mesh);
  std::vector<double> out(mesh.num_faces());
  for (std::size_t f = 0; f < out.size(); ++f)
    out[f] = std::min({a[3 * f], a[3 * f + 1], a[3 * f + 2]});
  return out;
}

// ---- statistics ------------------------------------------------------------------------

Histogram::Histogram(double lo_, double hi_, std::size_t bins) : lo(lo_), hi(hi_) {
  if (!(lo < hi) || bins == 0)
    throw Error("Histogram: need lo < hi and at least one bin (got [" + std::to_string(lo) +
                ", " + std::to_string(hi) + "], " + std::to_string(bins) + " bins)");
  counts.assign(bins, 0);
}

void Histogram::add(double v) {
  if (std::isnan(v)) { ++nan; return; }
  if (v < lo) { ++below; return; }
  if (v > hi) { ++above; return; }
  std::size_t nb = counts.size();
  std::size_t i = std::size_t((v - lo) / (hi - lo) * double(nb));
  ++counts[std::min(i, nb - 1)];
}

void Histogram::add(const std::vector<double>& values) {
  for (double v : values) add(v);
}

std::uint64_t Histogram::total() const {
  std::uint64_t s = below + above + nan;
  for (std::uint64_t c : counts) s += c;
  return s;
}

Histogram make_histogram(const std::vector<double>& values, double lo, double hi,
                         std::size_t bins) {
  Histogram h(lo, hi, bins);
  h.add(values);
  return h;
}

QualitySummary summarize(const std::vector<double>& values, const std::vector<double>& thresholds) {
  QualitySummary s;
  s.thresholds = thresholds;
  s.below.assign(thresholds.size(), 0);
  std::vector<double> v;
  v.reserve(values.size());
  for (double x : values)
    if (!std::isnan(x)) v.push_back(x);
  s.count = v.size();
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  s.min = v.front();
  s.max = v.back();
  double sum = 0;
  for (double x : v) sum += x;
  s.mean = sum / double(v.size());
  auto pct = [&](double p) {
    double pos = p / 100.0 * double(v.size() - 1);
    std::size_t i = std::size_t(pos);
    if (i + 1 >= v.size()) return v.back();
    double f = pos - double(i);
    return v[i] + f * (v[i + 1] - v[i]);
  };
  s.p1 = pct(1); s.p5 = pct(5); s.p25 = pct(25); s.p50 = pct(50);
  s.p75 = pct(75); s.p95 = pct(95); s.p99 = pct(99);
  for (std::size_t k = 0; k < thresholds.size(); ++k)
    s.below[k] = std::size_t(std::lower_bound(v.begin(), v.end(), thresholds[k]) - v.begin());
  return s;
}

}  // namespace vseg
