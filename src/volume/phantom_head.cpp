// CT head phantom: layered implicit anatomy, partial-volume rasterisation, PSF and noise.
//
// Legend: q point in model mm (world / head_scale, head centre at 0); r = |q|, w = q / r;
// rho_k(w) radius of surface k in direction w; every interface is the zero set of a
// function f_m (negative on its inner side), all evaluated together by HeadModel::eval.
// vm(w, c, kappa) = exp(-(1 - w.c) / kappa) is a smooth bump on the sphere of directions,
// 1 at w = c, with angular width ~ sqrt(kappa) rad; its gradient vanishes at w = c.
#include "volume/phantom_head.hpp"

#include "core/report.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>

#include "core/error.hpp"
#include "volume/gaussian.hpp"
#include "volume/phantom_solids.hpp"

namespace vseg {

const char* head_label_name(HeadLabel l) {
  switch (l) {
    case HeadLabel::air: return "air";
    case HeadLabel::soft: return "soft";
    case HeadLabel::fat: return "fat";
    case HeadLabel::cortical: return "cortical";
    case HeadLabel::diploe: return "diploe";
    case HeadLabel::csf: return "csf";
    case HeadLabel::grey: return "grey";
    case HeadLabel::white: return "white";
    case HeadLabel::sinus: return "sinus";
  }
  return "?";
}

std::array<double, 2> head_label_hu_range(HeadLabel l) {
  switch (l) {
    case HeadLabel::air: return {-1000, -1000};
    case HeadLabel::soft: return {30, 50};
    case HeadLabel::fat: return {-110, -70};
    case HeadLabel::cortical: return {1200, 1800};
    case HeadLabel::diploe: return {400, 700};
    case HeadLabel::csf: return {0, 15};
    case HeadLabel::grey: return {30, 45};
    case HeadLabel::white: return {20, 35};
    case HeadLabel::sinus: return {-1000, -900};
  }
  return {0, 0};
}

namespace {

// Head outer ellipsoid semi-axes (mm, adult) and the shape's deformation.
constexpr double kA = 74, kB = 94, kC = 86;
constexpr int kM = 17;  // number of interface functions
enum Fn {
  F_SKIN, F_FAT_OUT, F_FAT_IN, F_BONE_OUT, F_DIP_OUT, F_DIP_IN, F_BONE_IN, F_BRAIN, F_WM,
  F_VENT_L, F_VENT_R, F_SIN0, F_SIN1, F_SIN2, F_SHELL0, F_SHELL1, F_SHELL2
};
// Tissue classes (finer than labels: the cortical tables keep their own HU).
enum Tissue { T_AIR, T_SOFT, T_FAT, T_OUTER, T_DIPLOE, T_INNER, T_SHELL, T_CSF, T_GREY, T_WHITE, T_SINUS, T_COUNT };
constexpr std::uint8_t kTissueLabel[T_COUNT] = {0, 1, 2, 3, 4, 3, 3, 5, 6, 7, 8};
// Bounds on |grad f_m| used by the uniform-voxel test: measured maxima over the default head
// are 1.04-1.08 for the outer surfaces, ventricles and frontal sinus, and up to 1.76 for the
// inner skull, brain and maxillary sinuses (steep thickness bumps); ~15% margin on top.
constexpr double kLip[17] = {1.25, 1.25, 1.25, 1.25, 1.25, 2.0, 2.0, 2.0, 2.0,
                             1.25, 1.25, 1.25, 2.0, 2.0, 1.25, 2.0, 2.0};
static_assert(sizeof(kLip) / sizeof(kLip[0]) == kM);

inline double vm(Vec3 w, Vec3 c, double kappa) { return std::exp(-(1.0 - dot(w, c)) / kappa); }

// Radius of the outer head surface: ellipsoid radius times a low-frequency deformation whose
// angular gradient vanishes at w = (+-1, 0, 0).
inline double rho_skin(Vec3 w) {
  double e = 1.0 / std::sqrt(w.x * w.x / (kA * kA) + w.y * w.y / (kB * kB) + w.z * w.z / (kC * kC));
  return e * (1.0 + 0.025 * w.y * w.z - 0.02 * w.y * w.y * w.y + 0.02 * w.z * w.z * w.z);
}

struct Sinus {
  Vec3 dir, e1, e2;          // centre direction and tangent basis
  double th1, th2, tauh;     // angular half-widths (gnomonic units) and depth half-width (fraction of skull)
  double th1s, th2s, tauhs;  // the same for the cortical shell
  double mm_air, mm_shell;   // smallest semi-axis in mm (scales the function to ~ mm)
};

struct HeadModel {
  double t_min = 1.5;  // model mm
  double shell = 1.2;  // sinus wall thickness, model mm
  Sinus sin[3];
  Vec3 vent_c[2] = {{9, -4, 14}, {-9, -4, 14}};
  Vec3 vent_a{4.5, 22, 7};
  double bump[3] = {10, 24, 24};

  // Skull geometry at direction w: outer radius and total thickness.
  void skull(Vec3 w, double& rho_bone_out, double& t_skull, double& rho_fat_out, double& rho_fat_in,
             double& wt) const {
    const double rs = rho_skin(w);
    // max(vm(w, +x, kappa), vm(w, -x, kappa)) = exp(-(1 - |w_x|) / kappa); kappa 0.06 and 0.12.
    wt = std::exp(-(1.0 - std::fabs(w.x)) / 0.06);
    const double wm = std::sqrt(wt);
    rho_fat_out = rs - 1.5;
    rho_fat_in = rho_fat_out - (3.0 + 1.0 * (1.0 - w.z * w.z));
    rho_bone_out = rho_fat_in - (1.5 + 8.0 * wm);
    double t_vault = 6.0 + 1.0 * w.z * w.z + 1.5 * std::max(0.0, w.y) * std::max(0.0, w.y) +
                     0.6 * std::sin(3.0 * w.x + 1.0) * std::cos(2.0 * w.y);
    for (int s = 0; s < 3; ++s) t_vault += bump[s] * vm(w, sin[s].dir, 0.05);
    t_skull = t_min + (1.0 - wt) * (std::max(t_vault, t_min) - t_min);
  }

  // All interface functions at model point q (mm). When f_skin > air_cut only f[F_SKIN] is
  // computed (the point and its neighbourhood are outside the head; classify reads nothing else).
  void eval(Vec3 q, double* f, double air_cut = 1e300) const {
    double r = norm(q);
    Vec3 w = r > 1e-12 ? q / r : Vec3{0, 0, 1};
    const double rs = rho_skin(w);
    f[F_SKIN] = r - rs;
    if (f[F_SKIN] > air_cut) return;
    double rbo, ts, rfo, rfi, wt;
    skull(w, rbo, ts, rfo, rfi, wt);
    const double t_dip = 0.7 * std::max(0.0, ts - 3.0);
    const double rbi = rbo - ts;
    const double rdo = rbo - 0.55 * (ts - t_dip);
    const double rdi = rbi + 0.45 * (ts - t_dip);
    const double rbr = rbi - (1.5 + 0.5 * (1.0 + w.z));
    const double rwm = rbr - (3.5 + 0.8 * std::sin(7.0 * w.x) * std::sin(6.0 * w.y + 0.5) * std::cos(5.0 * w.z));
    f[F_FAT_OUT] = r - rfo;
    f[F_FAT_IN] = r - rfi;
    f[F_BONE_OUT] = r - rbo;
    f[F_DIP_OUT] = r - rdo;
    f[F_DIP_IN] = r - rdi;
    f[F_BONE_IN] = r - rbi;
    f[F_BRAIN] = r - rbr;
    f[F_WM] = r - rwm;
    // Lateral ventricles: bent, slightly diverging ellipsoids.
    for (int v = 0; v < 2; ++v) {
      Vec3 d = q - vent_c[v];
      double sx = v == 0 ? 1.0 : -1.0;
      double x = d.x - sx * 0.12 * d.y, y = d.y, z = d.z + 0.015 * d.y * d.y;
      double g = std::sqrt(x * x / (vent_a.x * vent_a.x) + y * y / (vent_a.y * vent_a.y) + z * z / (vent_a.z * vent_a.z));
      f[F_VENT_L + v] = (g - 1.0) * vent_a.x;
    }
    // Sinuses: ellipsoids in (gnomonic tangent coordinates, relative depth in the skull).
    const double tau = (rbo - r) / ts;
    for (int s = 0; s < 3; ++s) {
      const Sinus& S = sin[s];
      // Gnomonic coordinates (tangent-plane projection) for w.dir >= 1/2; beyond, the
      // denominator is frozen and a penalty grows continuously, so the far hemisphere (where
      // the projection would wrap around) stays outside and f is continuous everywhere.
      const double c = dot(w, S.dir), ce = std::max(c, 0.5), pen = std::max(0.0, 0.5 - c) / 0.05;
      double xi = dot(w, S.e1) / ce, eta = dot(w, S.e2) / ce, dt = tau - 0.5;
      double ga = std::sqrt(xi * xi / (S.th1 * S.th1) + eta * eta / (S.th2 * S.th2) + dt * dt / (S.tauh * S.tauh) + pen * pen);
      double gs = std::sqrt(xi * xi / (S.th1s * S.th1s) + eta * eta / (S.th2s * S.th2s) + dt * dt / (S.tauhs * S.tauhs) + pen * pen);
      f[F_SIN0 + s] = (ga - 1.0) * S.mm_air;
      f[F_SHELL0 + s] = (gs - 1.0) * S.mm_shell;
    }
  }

  // The tissue decision list. pos(m) answers "f_m > 0" and neg(m) "f_m < 0"; only the
  // functions on the path to the answer are consulted.
  template <class Pos, class Neg>
  static Tissue decide(Pos pos, Neg neg) {
    if (pos(F_SKIN)) return T_AIR;
    for (int s = 0; s < 3; ++s)
      if (neg(F_SHELL0 + s)) return neg(F_SIN0 + s) ? T_SINUS : T_SHELL;
    if (pos(F_FAT_OUT)) return T_SOFT;
    if (pos(F_FAT_IN)) return T_FAT;
    if (pos(F_BONE_OUT)) return T_SOFT;
    if (pos(F_DIP_OUT)) return T_OUTER;
    if (pos(F_DIP_IN)) return T_DIPLOE;
    if (pos(F_BONE_IN)) return T_INNER;
    if (pos(F_BRAIN)) return T_CSF;
    if (neg(F_VENT_L) || neg(F_VENT_R)) return T_CSF;
    if (pos(F_WM)) return T_GREY;
    return T_WHITE;
  }
  static Tissue classify(const double* f) {
    return decide([&](int m) { return f[m] > 0; }, [&](int m) { return f[m] < 0; });
  }
  // Classifies the voxel centre and reports whether every sub-cell has the same tissue: each
  // consulted f_m must keep its sign over the voxel, |f_m| > kLip[m] * half_diag.
  static Tissue classify_stable(const double* f, double half_diag, bool& stable) {
    stable = true;
    auto check = [&](int m) {
      if (std::fabs(f[m]) <= kLip[m] * half_diag) stable = false;
    };
    return decide([&](int m) { check(m); return f[m] > 0; }, [&](int m) { check(m); return f[m] < 0; });
  }
};

Vec3 unit(Vec3 v) { return v / norm(v); }

HeadModel build_model(double t_min_model) {
  HeadModel m;
  m.t_min = t_min_model;
  const Vec3 dirs[3] = {unit({0, -0.9, 0.40}), unit({0.40, -0.80, -0.45}), unit({-0.40, -0.80, -0.45})};
  const double th[3][3] = {{0.14, 0.08, 0.28}, {0.12, 0.15, 0.30}, {0.12, 0.15, 0.30}};
  for (int s = 0; s < 3; ++s) {
    Sinus& S = m.sin[s];
    S.dir = dirs[s];
    S.e1 = unit(Vec3{1, 0, 0} - dirs[s].x * dirs[s]);
    S.e2 = cross(S.dir, S.e1);
    S.th1 = th[s][0];
    S.th2 = th[s][1];
    S.tauh = th[s][2];
  }
  // Shell widths need the skull at each sinus centre (computed with the bumps in place).
  for (int s = 0; s < 3; ++s) {
    Sinus& S = m.sin[s];
    double rbo, ts, rfo, rfi, wt;
    m.skull(S.dir, rbo, ts, rfo, rfi, wt);
    const double rc = rbo - 0.5 * ts;  // radius of the sinus centre
    S.th1s = S.th1 + m.shell / rc;
    S.th2s = S.th2 + m.shell / rc;
    S.tauhs = S.tauh + m.shell / ts;
    S.mm_air = std::min(std::min(S.th1, S.th2) * rc, S.tauh * ts);
    S.mm_shell = std::min(std::min(S.th1s, S.th2s) * rc, S.tauhs * ts);
  }
  return m;
}

// Largest |coordinate| of the head surface along each axis (adult mm), by sampling directions
// (computed once: the shape is fixed).
Vec3 compute_head_half_extent() {
  Vec3 e{0, 0, 0};
  const int nt = 96, np = 192;
  for (int a = 0; a <= nt; ++a) {
    double th = 3.14159265358979323846 * a / nt;
    for (int b = 0; b < np; ++b) {
      double ph = 2 * 3.14159265358979323846 * b / np;
      Vec3 w{std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th)};
      double r = rho_skin(w);
      for (int c = 0; c < 3; ++c) e[c] = std::max(e[c], std::fabs(w[c]) * r);
    }
  }
  return 1.01 * e;  // sampling margin
}
Vec3 head_half_extent() {
  static const Vec3 e = compute_head_half_extent();
  return e;
}

struct Resolved {
  Grid grid;
  double scale = 1;
};

Resolved resolve(const HeadPhantomParams& p) {
  const std::string what = "head phantom";
  if (!(p.fit_fraction > 0 && p.fit_fraction <= 1)) throw Error(what + ": fit_fraction must be in (0, 1]");
  if (p.supersample < 1 || p.supersample > 16) throw Error(what + ": supersample must be in 1..16");
  if (!(p.min_skull_thickness_vox > 0) || !std::isfinite(p.min_skull_thickness_vox))
    throw Error(what + ": min_skull_thickness_vox must be positive");
  if (!(p.noise_sigma_hu >= 0) || !(p.blur_sigma_mm >= 0) || !(p.head_scale >= 0))
    throw Error(what + ": noise, blur and head_scale must be non-negative");
  const bool dims_zero = p.dims[0] == 0 && p.dims[1] == 0 && p.dims[2] == 0;
  const bool dims_all = p.dims[0] > 0 && p.dims[1] > 0 && p.dims[2] > 0;
  const bool sp_zero = p.spacing.x == 0 && p.spacing.y == 0 && p.spacing.z == 0;
  if (!dims_zero && !dims_all) throw Error(what + ": dims must be all positive or all 0 (automatic)");
  if (!sp_zero && !(p.spacing.x > 0 && p.spacing.y > 0 && p.spacing.z > 0 && std::isfinite(p.spacing.x) &&
                    std::isfinite(p.spacing.y) && std::isfinite(p.spacing.z)))
    throw Error(what + ": spacing must be all positive or all 0 (automatic)");
  const Vec3 ext = 2.0 * head_half_extent();
  Resolved out;
  Grid& g = out.grid;
  if (sp_zero) {
    g.dims = dims_zero ? std::array<std::int64_t, 3>{176, 176, 176} : p.dims;
    double s = 0;
    for (int a = 0; a < 3; ++a) s = std::max(s, ext[a] / (p.fit_fraction * double(g.dims[a])));
    g.spacing = {s, s, s};
    out.scale = p.head_scale > 0 ? p.head_scale : 1.0;
  } else {
    g.spacing = p.spacing;
    if (dims_zero) {
      for (int a = 0; a < 3; ++a) g.dims[a] = std::int64_t(std::ceil(ext[a] / (p.fit_fraction * g.spacing[a])));
      out.scale = p.head_scale > 0 ? p.head_scale : 1.0;
    } else {
      g.dims = p.dims;
      double fit = 1.0;
      for (int a = 0; a < 3; ++a) fit = std::min(fit, p.fit_fraction * double(g.dims[a]) * g.spacing[a] / ext[a]);
      out.scale = p.head_scale > 0 ? p.head_scale : fit;
    }
  }
  for (int a = 0; a < 3; ++a) g.origin[a] = -0.5 * double(g.dims[a] - 1) * g.spacing[a];
  validate_grid(g, what);
  return out;
}

}  // namespace

Grid head_phantom_grid(const HeadPhantomParams& p) { return resolve(p).grid; }
double head_phantom_scale(const HeadPhantomParams& p) { return resolve(p).scale; }

double head_skull_thickness_mm(const HeadPhantomParams& p, Vec3 w) {
  Resolved res = resolve(p);
  HeadModel m = build_model(p.min_skull_thickness_vox * res.grid.spacing.x / res.scale);
  double rbo, ts, rfo, rfi, wt;
  m.skull(unit(w), rbo, ts, rfo, rfi, wt);
  return ts * res.scale;
}

HeadPhantom make_head_phantom(const HeadPhantomParams& p) {
  const Resolved res = resolve(p);
  const Grid& g = res.grid;
  const double scale = res.scale;
  const HeadModel model = build_model(p.min_skull_thickness_vox * g.spacing.x / scale);
  const int n = p.supersample;

  // Tissue HU (the diploe's spatial variation is added per voxel centre).
  double hu[T_COUNT];
  hu[T_AIR] = p.hu_air;
  hu[T_SOFT] = p.hu_soft;
  hu[T_FAT] = p.hu_fat;
  hu[T_OUTER] = p.hu_outer_table;
  hu[T_DIPLOE] = p.hu_diploe;
  hu[T_INNER] = p.hu_inner_table;
  hu[T_SHELL] = p.hu_sinus_wall;
  hu[T_CSF] = p.hu_csf;
  hu[T_GREY] = p.hu_grey;
  hu[T_WHITE] = p.hu_white;
  hu[T_SINUS] = p.hu_sinus;

  HeadPhantom out;
  out.head_scale = scale;
  out.hu = Volume<float>(g, 0.0f);
  out.labels = Volume<std::uint8_t>(g, 0);

  // Sub-cell offsets from the voxel centre, in world mm.
  std::vector<Vec3> offs;
  offs.reserve(std::size_t(n) * n * n);
  for (int sk = 0; sk < n; ++sk)
    for (int sj = 0; sj < n; ++sj)
      for (int si = 0; si < n; ++si)
        offs.push_back({((si + 0.5) / n - 0.5) * g.spacing.x, ((sj + 0.5) / n - 0.5) * g.spacing.y,
                        ((sk + 0.5) / n - 0.5) * g.spacing.z});
  // f in world mm = scale * f_model(p / scale); the uniform test uses the world voxel size.
  const double half_diag = 0.5 * norm(g.spacing);
  const double air_cut = 1.25 * half_diag;  // >= kLip[F_SKIN] * half_diag
  const double fd = 1e-3;                   // world mm, forward-difference step
  const std::int64_t nx = g.nx(), ny = g.ny(), nz = g.nz();
  const double inv_n3 = 1.0 / double(offs.size());
  auto eval_world = [&](Vec3 pw, double* f, double cut) {
    model.eval(pw / scale, f, cut / scale);
    for (int m = 0; m < kM; ++m) f[m] *= scale;
  };

  Progress progress("head phantom", std::uint64_t(nz));
#pragma omp parallel for schedule(dynamic, 1)
  for (std::int64_t k = 0; k < nz; ++k) {
    double f[kM], gx[kM], gy[kM], gz[kM], fl[kM];
    int count[T_COUNT];
    for (std::int64_t j = 0; j < ny; ++j)
      for (std::int64_t i = 0; i < nx; ++i) {
        const Vec3 pc = g.index_to_world({double(i), double(j), double(k)});
        eval_world(pc, f, n == 1 ? 0.0 : air_cut);
        bool uniform = false;
        const Tissue tc = HeadModel::classify_stable(f, half_diag, uniform);
        const std::size_t idx = g.index(i, j, k);
        if (tc == T_AIR && uniform) {
          out.hu.data[idx] = float(p.hu_air);
          out.labels.data[idx] = 0;
          continue;
        }
        const Vec3 qm = pc / scale;
        double huv[T_COUNT];
        std::copy(hu, hu + T_COUNT, huv);
        huv[T_DIPLOE] = p.hu_diploe + p.hu_diploe_variation * std::sin(0.21 * qm.x + 0.3) *
                                          std::sin(0.17 * qm.y + 1.1) * std::sin(0.23 * qm.z + 0.7);
        if (uniform || n == 1) {
          out.hu.data[idx] = float(huv[tc]);
          out.labels.data[idx] = kTissueLabel[tc];
          continue;
        }
        std::fill(count, count + T_COUNT, 0);
        // Curved compact shapes (ventricles, sinuses and their walls; radii 4-15 mm) are
        // evaluated exactly wherever they cross the voxel: a first-order model of them errs by
        // ~h^2 / (8 radius). The layered surfaces (radii 60-95 mm, smooth thickness
        // variations) are linearised.
        bool exact = p.exhaustive;
        for (int m = F_VENT_L; m < kM && !exact; ++m) exact = std::fabs(f[m]) <= kLip[m] * half_diag;
        if (exact) {
          for (const Vec3& o : offs) {
            eval_world(pc + o, fl, 1e300);
            ++count[HeadModel::classify(fl)];
          }
        } else {
          eval_world(pc + Vec3{fd, 0, 0}, gx, 1e300);
          eval_world(pc + Vec3{0, fd, 0}, gy, 1e300);
          eval_world(pc + Vec3{0, 0, fd}, gz, 1e300);
          for (int m = 0; m < kM; ++m) {
            gx[m] = (gx[m] - f[m]) / fd;
            gy[m] = (gy[m] - f[m]) / fd;
            gz[m] = (gz[m] - f[m]) / fd;
          }
          for (const Vec3& o : offs) {
            auto lin = [&](int m) { return f[m] + gx[m] * o.x + gy[m] * o.y + gz[m] * o.z; };
            ++count[HeadModel::decide([&](int m) { return lin(m) > 0; }, [&](int m) { return lin(m) < 0; })];
          }
        }
        double acc = 0;
        for (int t = 0; t < T_COUNT; ++t) acc += count[t] * huv[t];
        // Majority label: tissues map to labels many-to-one (the cortical classes), so vote
        // on labels; ties keep the centre's label.
        int lab_count[kHeadLabelCount] = {0};
        for (int t = 0; t < T_COUNT; ++t) lab_count[kTissueLabel[t]] += count[t];
        int lab = kTissueLabel[tc];
        for (int l = 0; l < kHeadLabelCount; ++l)
          if (lab_count[l] > lab_count[lab]) lab = l;
        out.hu.data[idx] = float(acc * inv_n3);
        out.labels.data[idx] = std::uint8_t(lab);
      }
    progress.advance();
  }
  progress.finish();

  if (p.blur_sigma_mm > 0) out.hu = gaussian_filter(out.hu, Vec3{p.blur_sigma_mm, p.blur_sigma_mm, p.blur_sigma_mm});
  add_gaussian_noise(out.hu, p.noise_sigma_hu, p.seed);
  return out;
}

}  // namespace vseg
