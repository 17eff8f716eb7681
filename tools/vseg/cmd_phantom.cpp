// vseg phantom NAME -o FILE [--size N|NxNxN] [--spacing s|sx,sy,sz] [--noise SIGMA]
//                           [--blur SIGMA_MM] [--supersample N] [--seed S]
//
//   NAME = box cylinder cone hemisphere pyramid sphere   analytic test solids (thesis §6.1)
//          head                                          CT head phantom in HU
//          mesh:PATH                                     voxelised closed triangle mesh
//
// Writes FILE (any volume format write_volume knows, by extension) and the label volume
// <stem>_labels.<ext> next to it (uint8): for the head the tissue labels (legend in
// volume/phantom_head.hpp), for solids and meshes the inside mask (noise-free partial-volume
// fraction >= 0.5).
//   solids: float32 intensity = partial-volume fraction in [0, 1] (+ blur, + noise);
//           default 128^3 at 1 mm; the solid fills ~70% of the box (volume/phantom_solids.hpp).
//   mesh:   float32 fraction like the solids; the mesh bounding box fills 80% of the grid:
//           default 128 voxels along its longest side, isotropic; --size N or NxNxN fixes the
//           grid (spacing fitted), --spacing fixes the voxel (dims fitted), both fix both.
//   head:   int16 HU (rounded, saturated); default 176^3 with the spacing that fits the head,
//           noise 20 HU, PSF blur 0.6 mm; --spacing alone fits the dims, both shrink the head
//           if needed.
// Defaults: --noise 0 and --blur 0 for solids and meshes, --supersample 4, --seed 1.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <string>

#include "cli.hpp"
#include "core/error.hpp"
#include "core/file_util.hpp"
#include "core/report.hpp"
#include "io/mesh_io.hpp"
#include "io/volume_io.hpp"
#include "surface/voxelize.hpp"
#include "volume/phantom_head.hpp"
#include "volume/phantom_solids.hpp"

namespace vseg {
namespace {

// "<stem>_labels<ext>" with compound extensions kept: head.nii.gz -> head_labels.nii.gz.
std::string labels_path(const std::string& path) {
  const std::string ext = file_extension(path);
  return path.substr(0, path.size() - ext.size()) + "_labels" + ext;
}

std::array<std::int64_t, 3> parse_size(const std::string& s) {
  std::vector<double> v = cli::parse_numbers(s, "--size");
  if (v.size() == 1) v = {v[0], v[0], v[0]};
  if (v.size() != 3) throw Error("--size expects N or NxNxN, got '" + s + "'");
  std::array<std::int64_t, 3> d{};
  for (int a = 0; a < 3; ++a) {
    if (!(v[a] >= 1 && v[a] <= 1e5) || v[a] != std::floor(v[a]))
      throw Error("--size expects positive integers, got '" + s + "'");
    d[a] = std::int64_t(v[a]);
  }
  return d;
}

Vec3 parse_spacing(const std::string& s) {
  std::vector<double> v = cli::parse_numbers(s, "--spacing");
  if (v.size() == 1) v = {v[0], v[0], v[0]};
  if (v.size() != 3) throw Error("--spacing expects s or sx,sy,sz, got '" + s + "'");
  for (double x : v)
    if (!(x > 0) || !std::isfinite(x)) throw Error("--spacing must be positive, got '" + s + "'");
  return {v[0], v[1], v[2]};
}

Volume<std::int16_t> to_hu16(const Volume<float>& v) {
  Volume<std::int16_t> out(v.grid(), 0);
  for (std::size_t n = 0; n < v.data.size(); ++n) {
    double x = std::nearbyint(double(v.data[n]));
    x = std::min(32767.0, std::max(-32768.0, x));
    out.data[n] = std::int16_t(x);
  }
  return out;
}

// Grid for a mesh: its bounding box fills `fill` of the grid, centred.
Grid mesh_grid(const TriMesh& mesh, const std::string& what, bool have_size, std::array<std::int64_t, 3> dims,
               bool have_spacing, Vec3 spacing) {
  if (mesh.num_points() == 0) throw Error(what + ": mesh has no points");
  Vec3 lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
  for (std::size_t v = 0; v < mesh.num_points(); ++v) {
    Vec3 p = mesh.points[v];
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], p[a]);
      hi[a] = std::max(hi[a], p[a]);
    }
  }
  const double fill = 0.8;
  Vec3 ext = hi - lo;
  double emax = std::max(ext.x, std::max(ext.y, ext.z));
  if (!(emax > 0) || !std::isfinite(emax)) throw Error(what + ": mesh bounding box is empty or not finite");
  for (int a = 0; a < 3; ++a) ext[a] = std::max(ext[a], 1e-3 * emax);
  Grid g;
  if (have_spacing) {
    g.spacing = spacing;
  } else {
    std::array<std::int64_t, 3> d = have_size ? dims : std::array<std::int64_t, 3>{128, 128, 128};
    double s = 0;
    if (have_size) {
      for (int a = 0; a < 3; ++a) s = std::max(s, ext[a] / (fill * double(d[a])));
    } else {
      s = emax / (fill * 128.0);
    }
    g.spacing = {s, s, s};
  }
  if (have_size) {
    g.dims = dims;
  } else {
    for (int a = 0; a < 3; ++a) {
      const double n = std::ceil(ext[a] / (fill * g.spacing[a]));
      if (!(n < 1e9)) {  // converted to int64 only when it fits; validate_grid judges the total
        char b[160];
        std::snprintf(b, sizeof b, ": a spacing of %.6g mm needs %.6g voxels along axis %d", g.spacing[a], n, a);
        throw Error(what + b);
      }
      g.dims[a] = std::max<std::int64_t>(1, std::int64_t(n));
    }
  }
  Vec3 c = 0.5 * (lo + hi);
  for (int a = 0; a < 3; ++a) g.origin[a] = c[a] - 0.5 * double(g.dims[a] - 1) * g.spacing[a];
  validate_grid(g, what + ": voxel grid");
  check_grid_range(g, what + ": voxel grid");
  return g;
}

// Writes the volume and its labels; if the second write fails the first file is removed, so
// a failure leaves neither behind. (No stage timer here: its line would precede the error.)
template <class T>
void write_both(const std::string& path, const Volume<T>& v, const std::string& lab_path, const Volume<std::uint8_t>& l) {
  write_volume(path, v);
  try {
    write_volume(lab_path, l);
  } catch (...) {
    std::error_code ec;
    std::filesystem::remove(path, ec);
    throw;
  }
}

void print_written(const std::string& path, const Grid& g) {
  if (is_quiet()) return;
  std::printf("wrote %s (%lld x %lld x %lld, spacing %.6g x %.6g x %.6g mm)\n", path.c_str(), (long long)g.nx(),
              (long long)g.ny(), (long long)g.nz(), g.spacing.x, g.spacing.y, g.spacing.z);
}

int run_phantom(cli::Args& args) {
  const std::string name = args.positional("NAME");
  const std::string out = args.take_string("--output");
  auto size_s = args.take("--size");
  auto spacing_s = args.take("--spacing");
  const bool is_head = name == "head";
  const HeadPhantomParams head_defaults;
  const double noise = args.take_double("--noise", is_head ? head_defaults.noise_sigma_hu : 0.0);
  const double blur = args.take_double("--blur", is_head ? head_defaults.blur_sigma_mm : 0.0);
  const long long ss = args.take_int("--supersample");
  const long long seed = args.take_int("--seed");
  args.finish();
  if (!(noise >= 0) || !std::isfinite(noise)) throw Error("--noise must be >= 0");
  if (!(blur >= 0) || !std::isfinite(blur)) throw Error("--blur must be >= 0");
  if (ss < 1 || ss > 16) throw Error("--supersample must be in 1..16");
  if (seed < 0) throw Error("--seed must be >= 0");
  if (!is_volume_path(out)) throw Error(out + ": not a volume format vseg can write (by extension)");
  {
    std::filesystem::path parent = std::filesystem::path(out).parent_path();
    if (!parent.empty() && !std::filesystem::is_directory(parent)) throw Error(out + ": output directory does not exist");
  }
  const std::string lab_path = labels_path(out);
  const bool have_size = bool(size_s), have_spacing = bool(spacing_s);
  const std::array<std::int64_t, 3> dims = have_size ? parse_size(*size_s) : std::array<std::int64_t, 3>{128, 128, 128};
  const Vec3 spacing = have_spacing ? parse_spacing(*spacing_s) : Vec3{1, 1, 1};
  if (have_spacing) {  // the box from 0 to dims * spacing (or one voxel when the dims are fitted)
    Grid box;
    if (have_size) box.dims = dims;
    else box.dims = {1, 1, 1};
    box.spacing = spacing;
    check_grid_range(box, "--spacing " + *spacing_s);
  }

  if (is_head) {
    HeadPhantomParams p;
    if (have_size) p.dims = dims;
    if (have_spacing) p.spacing = spacing;
    p.noise_sigma_hu = noise;
    p.blur_sigma_mm = blur;
    p.supersample = int(ss);
    p.seed = std::uint64_t(seed);
    (void)head_phantom_grid(p);  // validates the parameters before the stage timer starts
    HeadPhantom h;
    {
      StageTimer t("phantom head");
      h = make_head_phantom(p);
    }
    write_both(out, to_hu16(h.hu), lab_path, h.labels);
    print_written(out, h.hu);
    print_written(lab_path, h.labels);
    if (!is_quiet()) {
      if (h.head_scale != 1.0) std::printf("head scaled by %.4g to fit the grid\n", h.head_scale);
      std::printf("labels:");
      for (int l = 0; l < kHeadLabelCount; ++l) std::printf(" %d=%s", l, head_label_name(HeadLabel(l)));
      std::printf("\n");
    }
    return 0;
  }

  Volume<float> frac;
  if (name.rfind("mesh:", 0) == 0) {
    const std::string mesh_path = name.substr(5);
    if (mesh_path.empty()) throw Error("mesh:PATH needs a path");
    // Input checks come before any stage timer, so a bad input prints exactly one line.
    TriMesh mesh = read_tri_mesh(mesh_path);
    if (std::size_t open = count_open_edges(mesh))
      throw Error(mesh_path + ": mesh is not closed (" + std::to_string(open) + " edges used by an odd number of triangles)");
    Grid g = mesh_grid(mesh, mesh_path, have_size, dims, have_spacing, spacing);
    StageTimer t("voxelize");
    frac = voxelize_mesh_fraction(mesh, g, int(ss), mesh_path);
  } else {
    SolidKind kind;
    if (!parse_solid_name(name, kind))
      throw Error("unknown phantom '" + name + "' (box cylinder cone hemisphere pyramid sphere head mesh:PATH)");
    Grid g;
    g.dims = dims;
    g.spacing = spacing;
    for (int a = 0; a < 3; ++a) g.origin[a] = -0.5 * double(g.dims[a] - 1) * g.spacing[a];
    validate_grid(g, "phantom grid");
    StageTimer t(std::string("phantom ") + name);
    frac = rasterize_solid_fraction(default_solid(kind, g), g, int(ss));
  }
  Volume<std::uint8_t> mask = threshold_mask(frac, 0.5f);
  {
    StageTimer t("blur and noise");
    blur_volume(frac, blur);
    add_gaussian_noise(frac, noise, std::uint64_t(seed));
  }
  write_both(out, frac, lab_path, mask);
  print_written(out, frac);
  print_written(lab_path, mask);
  return 0;
}

const HeadPhantomParams kHead{};

cli::Registrar reg_phantom{{
    .name = "phantom",
    .stage = cli::Stage::data,
    .rank = 3,
    .usage = "NAME",
    .summary = "synthetic volumes: test solids, CT head phantom, voxelised mesh (+ <stem>_labels)",
    .options =
        {
            cli::required("-o, --output", "FILE", "the volume; the labels go beside it as <stem>_labels.<ext>"),
            cli::described("--size", "N|NxNxN", "128; head: 176; mesh: 128 along its longest side", "grid dimensions"),
            cli::described("--spacing", "S|SX,SY,SZ", "1; head and mesh: fitted to the size", "voxel spacing, mm"),
            cli::described("--noise", "SIGMA", "0; head: " + cli::num(kHead.noise_sigma_hu) + " HU",
                           "additive Gaussian noise, intensity units"),
            cli::described("--blur", "MM", "0; head: " + cli::num(kHead.blur_sigma_mm),
                           "Gaussian blur (scanner PSF) sigma, mm"),
            cli::option("--supersample", "N", cli::num(kHead.supersample),
                        "N^3 sub-samples per voxel for the partial-volume fraction (1..16)"),
            cli::option("--seed", "S", cli::num(kHead.seed), "noise seed"),
        },
    .run = run_phantom,
    .details = {"NAME: box cylinder cone hemisphere pyramid sphere (analytic solids, §6.1), head (CT head phantom in",
                "HU), mesh:PATH (a closed triangle mesh, voxelised)"},
}};

}  // namespace
}  // namespace vseg
