// Tests of the software renderer (surface/render.hpp) and `vseg render`: the rasteriser
// against a brute-force twin (every sample centre against every triangle), coverage of a
// sphere, the depth test, the top-left rule on shared edges, normals, the colour map and bar,
// thread-count independence, refusals, and the CLI's PNG decoded back.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "cli_runner.hpp"
#include "core/error.hpp"
#include "core/file_util.hpp"
#include "error_of.hpp"
#include "io/gzip.hpp"
#include "io/mesh_io.hpp"
#include "surface/icosphere.hpp"
#include "surface/render.hpp"
#include "scratch_dir.hpp"

using namespace vseg;
using vseg::testing::error_of;

namespace {

// An axis-aligned square in the plane y = y0 (x in [x0, x1], z in [z0, z1]), facing -y.
TriMesh square_y(double y0, double x0, double x1, double z0, double z1) {
  TriMesh m;
  m.points.push_back({x0, y0, z0});
  m.points.push_back({x1, y0, z0});
  m.points.push_back({x1, y0, z1});
  m.points.push_back({x0, y0, z1});
  m.tri = {0, 1, 2, 0, 2, 3};  // normal (x1-x0, 0, 0) x (.., 0, z1-z0) points to -y
  return m;
}

TriMesh random_triangles(int n, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-10, 10);
  TriMesh m;
  for (int i = 0; i < n; ++i) {
    const Vec3 c{u(rng), u(rng), u(rng)};
    for (int k = 0; k < 3; ++k) m.points.push_back(c + 0.8 * Vec3{u(rng), u(rng), u(rng)});
    m.tri.insert(m.tri.end(), {std::uint32_t(3 * i), std::uint32_t(3 * i + 1), std::uint32_t(3 * i + 2)});
  }
  return m;
}

// The slow twin of fill_visibility: every sample centre against every triangle, inside by
// solving q = a + u (b - a) + v (c - a) with Cramer's rule (u, v >= 0, u + v <= 1), depth
// interpolated from u, v. `ambiguous` marks samples within eps of a triangle's edge or of a
// depth tie, where the two are allowed to differ.
struct Brute {
  std::vector<double> depth;
  std::vector<std::uint32_t> face;
  std::vector<char> ambiguous;
};
Brute brute_visibility(const std::vector<const TriMesh*>& meshes, const Camera& cam, int w, int h) {
  Brute b;
  b.depth.assign(std::size_t(w * h), INFINITY);
  b.face.assign(std::size_t(w * h), Visibility::NO_FACE);
  b.ambiguous.assign(std::size_t(w * h), 0);
  const double eps = 1e-9;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const std::size_t i = std::size_t(y * w + x);
      std::uint32_t g = 0;
      std::vector<double> depths;
      for (const TriMesh* m : meshes)
        for (std::size_t f = 0; f < m->num_faces(); ++f, ++g) {
          const Vec3 a = cam.project(m->points[m->tri[3 * f]]), bb = cam.project(m->points[m->tri[3 * f + 1]]),
                     c = cam.project(m->points[m->tri[3 * f + 2]]);
          const double e1x = bb.x - a.x, e1y = bb.y - a.y, e2x = c.x - a.x, e2y = c.y - a.y;
          const double det = e1x * e2y - e1y * e2x;
          if (det == 0) continue;
          const double px = x + 0.5 - a.x, py = y + 0.5 - a.y;
          const double u = (px * e2y - py * e2x) / det, v = (e1x * py - e1y * px) / det;
          const double least = std::min({u, v, 1 - u - v});
          if (std::abs(least) < eps) b.ambiguous[i] = 1;
          if (least < 0) continue;
          const double z = a.z + u * (bb.z - a.z) + v * (c.z - a.z);
          depths.push_back(z);
          if (z < b.depth[i]) {
            b.depth[i] = z;
            b.face[i] = g;
          }
        }
      std::sort(depths.begin(), depths.end());
      for (std::size_t k = 1; k < depths.size(); ++k)
        if (depths[k] - depths[0] < eps && k >= 1 && depths[k] != INFINITY) b.ambiguous[i] = 1;
    }
  return b;
}

double luminance(const Rgb& c) {
  auto lin = [](double v) { return v <= 0.04045 ? v / 12.92 : std::pow((v + 0.055) / 1.055, 2.4); };
  return 0.2126 * lin(c[0]) + 0.7152 * lin(c[1]) + 0.0722 * lin(c[2]);
}

bool near_color(std::array<std::uint8_t, 3> a, Rgb b, int tol) {
  for (int k = 0; k < 3; ++k)
    if (std::abs(int(a[std::size_t(k)]) - int(std::lround(255 * b[std::size_t(k)]))) > tol) return false;
  return true;
}

std::size_t count_not(const RgbImage& img, std::array<std::uint8_t, 3> bg) {
  std::size_t n = 0;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) n += img.at(x, y) != bg;
  return n;
}

std::uint32_t be32(const std::uint8_t* p) { return std::uint32_t(p[0]) << 24 | p[1] << 16 | p[2] << 8 | p[3]; }

// Decodes the PNGs io/png writes (8-bit RGB, filter 0 on each row): width, height, pixels.
RgbImage decode_rgb_png(const std::vector<std::uint8_t>& f) {
  RgbImage img;
  REQUIRE(f.size() > 8);
  std::size_t pos = 8;
  std::vector<std::uint8_t> idat;
  while (pos + 12 <= f.size()) {
    const std::uint32_t len = be32(&f[pos]);
    const std::string type(reinterpret_cast<const char*>(&f[pos + 4]), 4);
    if (type == "IHDR") {
      img.width = int(be32(&f[pos + 8]));
      img.height = int(be32(&f[pos + 12]));
      REQUIRE(f[pos + 16] == 8);
      REQUIRE(f[pos + 17] == 2);
    }
    if (type == "IDAT") idat.insert(idat.end(), f.begin() + std::ptrdiff_t(pos + 8), f.begin() + std::ptrdiff_t(pos + 8 + len));
    pos += 12 + len;
  }
  const std::vector<std::uint8_t> raw = zlib_decompress(idat.data(), idat.size(), "idat");
  const std::size_t row = 1 + 3 * std::size_t(img.width);
  REQUIRE(raw.size() == row * std::size_t(img.height));
  for (int y = 0; y < img.height; ++y) {
    REQUIRE(raw[std::size_t(y) * row] == 0);
    img.rgb.insert(img.rgb.end(), raw.begin() + std::ptrdiff_t(std::size_t(y) * row + 1),
                   raw.begin() + std::ptrdiff_t(std::size_t(y + 1) * row));
  }
  return img;
}

}  // namespace

TEST_CASE("fill_visibility: the same faces and depths as the brute-force twin on random triangles and a sphere") {
  for (std::uint32_t seed : {1u, 2u, 3u}) {
    CAPTURE(seed);
    const TriMesh tris = random_triangles(40, seed);
    const TriMesh sphere = icosphere(2, 4.0, {1, 2, -1});
    const std::vector<const TriMesh*> meshes{&tris, &sphere};
    const int w = 61, h = 47;
    const Camera cam = fit_camera(meshes, view_from_eye({0.3 + seed, -1, 0.7}), w, h, 0.02);
    const Visibility vis = fill_visibility(meshes, cam, w, h);
    const Brute b = brute_visibility(meshes, cam, w, h);
    std::size_t covered = 0, ambiguous = 0, mismatched = 0;
    for (std::size_t i = 0; i < b.face.size(); ++i) {
      covered += b.face[i] != Visibility::NO_FACE;
      if (b.ambiguous[i]) {
        ++ambiguous;
        continue;
      }
      if (vis.face[i] != b.face[i]) ++mismatched;
      if (b.face[i] != Visibility::NO_FACE && std::abs(vis.depth[i] - b.depth[i]) > 1e-9 * (1 + std::abs(b.depth[i])))
        ++mismatched;
    }
    CHECK(mismatched == 0);
    CHECK(covered > b.face.size() / 4);           // the scene fills the picture: the test has teeth
    CHECK(ambiguous * 100 < b.face.size());       // and few samples escape it
  }
}

TEST_CASE("fill_visibility: top-left rule - sample centres on shared edges are drawn exactly once") {
  // A 4 x 4 grid of 2-pixel cells over [0.5, 8.5]^2 in sample units, each cell split along a
  // diagonal: grid lines and diagonals run through sample centres.
  Camera cam;
  cam.dir = {0, 0, 1};
  cam.up = {0, -1, 0};
  cam.right = cross(cam.dir, cam.up);
  cam.centre = {0, 0, 0};
  cam.scale = 1;
  TriMesh grid;
  for (int j = 0; j <= 4; ++j)
    for (int i = 0; i <= 4; ++i) grid.points.push_back({0.5 + 2 * i, 0.5 + 2 * j, 0});
  for (int j = 0; j < 4; ++j)
    for (int i = 0; i < 4; ++i) {
      const std::uint32_t a = std::uint32_t(j * 5 + i), b = a + 1, c = a + 6, d = a + 5;
      if ((i + j) % 2) grid.tri.insert(grid.tri.end(), {a, b, c, a, c, d});
      else grid.tri.insert(grid.tri.end(), {a, b, d, b, c, d});
    }
  const int w = 12, h = 12;
  std::vector<int> hits(std::size_t(w * h), 0);
  for (std::size_t f = 0; f < grid.num_faces(); ++f) {
    TriMesh one;
    one.points = grid.points;
    one.tri = {grid.tri[3 * f], grid.tri[3 * f + 1], grid.tri[3 * f + 2]};
    const Visibility v = fill_visibility({&one}, cam, w, h);
    for (std::size_t i = 0; i < hits.size(); ++i) hits[i] += v.face[i] != Visibility::NO_FACE;
  }
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      CAPTURE(x);
      CAPTURE(y);
      // Inside [0.5, 8.5): the left and top sides of the square count, the right and bottom not.
      CHECK(hits[std::size_t(y * w + x)] == (x < 8 && y < 8 ? 1 : 0));
    }
}

TEST_CASE("render: a sphere of radius r covers pi (k r)^2 pixels, k the camera's pixels per mm") {
  const double r = 7.5;
  const TriMesh sphere = icosphere(4, r, {3, -2, 5});
  for (const std::string view : {"anterior", "superior", "iso"}) {
    CAPTURE(view);
    const int w = 160, h = 120;
    const Camera cam = fit_camera({&sphere}, view_preset(view), w, h, 0.1);
    const double expected = M_PI * (cam.scale * r) * (cam.scale * r);
    // Coverage of the samples (2 x 2 per pixel).
    const Visibility vis = fill_visibility({&sphere}, cam.scaled(2), 2 * w, 2 * h);
    const double area = double(std::count_if(vis.face.begin(), vis.face.end(), [](std::uint32_t f) { return f != Visibility::NO_FACE; })) / 4;
    CHECK(std::abs(area - expected) < 0.02 * expected);
    // The picture itself without supersampling: pixels not of the background.
    RenderOptions o;
    o.width = w;
    o.height = h;
    o.view = view_preset(view);
    o.margin = 0.1;
    o.supersample = 1;
    const RgbImage img = render_mesh(sphere, o);
    CHECK(std::abs(double(count_not(img, {255, 255, 255})) - expected) < 0.03 * expected);
  }
}

TEST_CASE("view presets: anterior shows the patient's left on the right and superior up (LPS)") {
  // Marker points: patient's left (+x), posterior (+y), superior (+z) of the origin.
  TriMesh m;
  for (const Vec3& p : {Vec3{0, 0, 0}, Vec3{1, 0, 0}, Vec3{0, 1, 0}, Vec3{0, 0, 1}}) m.points.push_back(p);
  m.tri = {0, 1, 2, 0, 2, 3, 0, 3, 1, 1, 3, 2};
  struct Case {
    std::string view;
    Vec3 to_right, to_top, away;  // world directions that go right, up and away from the eye
  };
  for (const Case& c : {Case{"anterior", {1, 0, 0}, {0, 0, 1}, {0, 1, 0}}, Case{"posterior", {-1, 0, 0}, {0, 0, 1}, {0, -1, 0}},
                        Case{"left", {0, 1, 0}, {0, 0, 1}, {-1, 0, 0}}, Case{"right", {0, -1, 0}, {0, 0, 1}, {1, 0, 0}},
                        Case{"superior", {-1, 0, 0}, {0, -1, 0}, {0, 0, -1}}, Case{"inferior", {1, 0, 0}, {0, -1, 0}, {0, 0, 1}}}) {
    CAPTURE(c.view);
    const Camera cam = fit_camera({&m}, view_preset(c.view), 100, 100, 0.1);
    const Vec3 o = cam.project({0, 0, 0}), r = cam.project(c.to_right), t = cam.project(c.to_top), a = cam.project(c.away);
    CHECK(r.x - o.x == doctest::Approx(cam.scale));
    CHECK(std::abs(r.y - o.y) < 1e-9);
    CHECK(o.y - t.y == doctest::Approx(cam.scale));  // rows grow downwards
    CHECK(a.z - o.z == doctest::Approx(1.0));         // farther from the eye
  }
  // iso: from anterior (-y), the patient's left (+x) and above (+z).
  const View iso = view_preset("iso");
  CHECK(iso.dir.x < 0);
  CHECK(iso.dir.y > 0);
  CHECK(iso.dir.z < 0);
}

TEST_CASE("render: a nearer surface occludes a farther one, whatever the mesh order") {
  // Seen from anterior (looking along +y): the square at y = -5 is nearer than the one at y = 5.
  const TriMesh near_sq = square_y(-5, -2, 2, -2, 2), far_sq = square_y(5, -4, 4, -4, 4);
  const Rgb red{0.9, 0.1, 0.1}, blue{0.1, 0.1, 0.9};
  RenderOptions o;
  o.width = 80;
  o.height = 80;
  o.view = view_preset("anterior");
  o.specular = 0;
  for (bool near_first : {true, false}) {
    CAPTURE(near_first);
    RenderItem a{&near_sq, red, {}, {}}, b{&far_sq, blue, {}, {}};
    const RgbImage img = render_meshes(near_first ? std::vector<RenderItem>{a, b} : std::vector<RenderItem>{b, a}, o);
    const auto centre = img.at(40, 40), edge = img.at(40, 12);  // inside both / inside the far one only
    CHECK(centre[0] > 200);
    CHECK(centre[2] < 60);
    CHECK(edge[2] > 200);
    CHECK(edge[0] < 60);
  }
  const Camera cam = fit_camera({&near_sq, &far_sq}, view_preset("anterior"), 80, 80, 0.04);
  const Visibility vis = fill_visibility({&far_sq, &near_sq}, cam, 80, 80);
  CHECK(vis.face[40 * 80 + 40] >= 2);  // a face of the second mesh (the near square)
  CHECK(vis.depth[40 * 80 + 40] == doctest::Approx(-5).epsilon(1e-12));
}

TEST_CASE("render: back faces show in the back tint, front faces in the mesh colour") {
  TriMesh sphere = icosphere(3, 5);
  RenderOptions o;
  o.width = o.height = 64;
  o.specular = 0;
  const Rgb grey{0.7, 0.7, 0.7};
  const auto front = render_mesh(sphere, o, grey).at(32, 32);
  for (std::size_t f = 0; f < sphere.num_faces(); ++f) std::swap(sphere.tri[3 * f + 1], sphere.tri[3 * f + 2]);
  const auto back = render_mesh(sphere, o, grey).at(32, 32);
  CHECK(std::abs(int(front[0]) - int(front[2])) < 3);  // grey
  CHECK(int(back[0]) > int(back[2]) + 60);             // red tint
  // Facing the headlight the front is lit by ambient + diffuse = 1: the colour itself.
  CHECK(std::abs(int(front[1]) - int(std::lround(255 * grey[1]))) <= 3);
}

TEST_CASE("icosphere: 20 * 4^levels faces on the sphere, closed, outward") {
  for (int levels : {0, 1, 3}) {
    CAPTURE(levels);
    const Vec3 c{1, -2, 3};
    const TriMesh m = icosphere(levels, 2.5, c);
    CHECK(m.num_faces() == std::size_t(20) << (2 * levels));
    CHECK(m.num_points() == 10 * (std::size_t(1) << (2 * levels)) + 2);
    for (std::size_t v = 0; v < m.num_points(); ++v) CHECK(norm(m.points[v] - c) == doctest::Approx(2.5));
    std::map<std::pair<std::uint32_t, std::uint32_t>, int> directed;  // each edge once in each direction
    double volume6 = 0;
    for (std::size_t f = 0; f < m.num_faces(); ++f) {
      const Vec3 p0 = m.points[m.tri[3 * f]] - c, p1 = m.points[m.tri[3 * f + 1]] - c, p2 = m.points[m.tri[3 * f + 2]] - c;
      CHECK(dot(cross(p1 - p0, p2 - p0), p0 + p1 + p2) > 0);  // outward
      volume6 += dot(p0, cross(p1, p2));
      for (int j = 0; j < 3; ++j) ++directed[{m.tri[3 * f + std::size_t(j)], m.tri[3 * f + std::size_t((j + 1) % 3)]}];
    }
    for (const auto& [e, n] : directed) {
      CHECK(n == 1);
      CHECK(directed.count({e.second, e.first}) == 1);
    }
    CHECK(volume6 / 6 < 4.0 / 3 * M_PI * 2.5 * 2.5 * 2.5);  // inscribed
    CHECK(volume6 / 6 > 0.6 * 4.0 / 3 * M_PI * 2.5 * 2.5 * 2.5);
  }
  CHECK(error_of([] { icosphere(11, 1); }) != "<no error>");
  CHECK(error_of([] { icosphere(2, 0); }) != "<no error>");
}

TEST_CASE("corner_normals: face normals at a cube's creases, the radial direction on a smooth sphere") {
  TriMesh cube;
  for (int k = 0; k < 8; ++k) cube.points.push_back({double(k & 1), double(k >> 1 & 1), double(k >> 2 & 1)});
  cube.tri = {0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, 0, 1, 4, 1, 5, 4, 2, 6, 3, 3, 6, 7, 0, 4, 2, 2, 4, 6, 1, 3, 5, 3, 7, 5};
  const std::vector<Vec3> cn = corner_normals(cube, 45);
  for (std::size_t f = 0; f < cube.num_faces(); ++f) {
    const Vec3 p0 = cube.points[cube.tri[3 * f]], p1 = cube.points[cube.tri[3 * f + 1]], p2 = cube.points[cube.tri[3 * f + 2]];
    const Vec3 n = normalized(cross(p1 - p0, p2 - p0));
    for (int j = 0; j < 3; ++j) CHECK(norm(cn[3 * f + std::size_t(j)] - n) < 1e-12);
    // Outward: the normal points away from the cube's centre.
    CHECK(dot(n, (p0 + p1 + p2) / 3 - Vec3{0.5, 0.5, 0.5}) > 0);
  }
  const TriMesh sphere = icosphere(3, 2);
  const std::vector<Vec3> sn = corner_normals(sphere, 180);
  double worst = 0;
  for (std::size_t k = 0; k < sphere.tri.size(); ++k)
    worst = std::max(worst, std::acos(std::min(1.0, dot(sn[k], normalized(sphere.points[sphere.tri[k]])))));
  CHECK(worst * 180 / M_PI < 1.0);
  // With a crease below the sphere's dihedral angles (~7.5 deg at 3 levels), normals stay per face.
  const std::vector<Vec3> sharp = corner_normals(sphere, 1);
  CHECK(norm(sharp[0] - sharp[1]) < 1e-12);
}

TEST_CASE("colormap_viridis: the published endpoints, luminance rising monotonically") {
  CHECK(near_color({0x44, 0x01, 0x54}, colormap_viridis(0), 0));
  CHECK(near_color({0xFD, 0xE7, 0x25}, colormap_viridis(1), 0));
  CHECK(near_color({0x44, 0x01, 0x54}, colormap_viridis(-3), 0));  // clamped
  double prev = -1;
  for (int i = 0; i <= 255; ++i) {
    const double l = luminance(colormap_viridis(i / 255.0));
    CHECK(l > prev);
    prev = l;
  }
  CHECK(std::isnan(colormap_viridis(NAN)[0]));
}

TEST_CASE("nice_ticks, tick_label and the bitmap font") {
  CHECK(nice_ticks(0, 1, 5) == std::vector<double>{0, 0.2, 0.4, 0.6000000000000001, 0.8, 1});
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-100, 100);
  for (int trial = 0; trial < 200; ++trial) {
    double lo = u(rng), hi = u(rng);
    if (lo > hi) std::swap(lo, hi);
    hi += 1e-3;
    CAPTURE(lo);
    CAPTURE(hi);
    const std::vector<double> t = nice_ticks(lo, hi, 5);
    REQUIRE(t.size() >= 2);
    CHECK(t.size() <= 11);
    const double step = t[1] - t[0];
    const double mant = step / std::pow(10.0, std::floor(std::log10(step) + 1e-9));
    CHECK((std::abs(mant - 1) < 1e-6 || std::abs(mant - 2) < 1e-6 || std::abs(mant - 5) < 1e-6));
    for (double v : t) CHECK((v >= lo - 1e-9 * step && v <= hi + 1e-9 * step));
  }
  CHECK(tick_label(0.2, 0.2) == "0.2");
  CHECK(tick_label(-1e-17, 0.5) == "0.0");
  CHECK(tick_label(-20, 10) == "-20");
  CHECK(tick_label(1.25, 0.05) == "1.25");
  // "8" at scale 2: 17 lit cells of 2 x 2 pixels; width 5 * 2.
  RgbImage img;
  img.width = 20;
  img.height = 20;
  img.rgb.assign(20 * 20 * 3, 255);
  draw_text(img, "8", 1, 1, 2, {0, 0, 0});
  CHECK(count_not(img, {255, 255, 255}) == 17 * 4);
  CHECK(text_width("8", 2) == 10);
  CHECK(text_width("mm", 1) == 11);
  CHECK(img.at(1, 1) == std::array<std::uint8_t, 3>{255, 255, 255});  // row 0 of "8" is .###.
  CHECK(img.at(3, 1) == std::array<std::uint8_t, 3>{0, 0, 0});
}

TEST_CASE("render: scalars give a colour bar with the map's ends and dark tick labels below it") {
  const TriMesh sphere = icosphere(3, 10);
  RenderItem it;
  it.mesh = &sphere;
  for (std::size_t v = 0; v < sphere.num_points(); ++v) it.vertex_scalars.push_back(sphere.points[v].z);
  RenderOptions o;
  o.width = 300;
  o.height = 300;
  o.bar_label = "mm";
  const RgbImage with = render_meshes({it}, o);
  // Find the bar: the row of the strip where the leftmost coloured pixel is the map's start.
  int bar_row = -1, x_first = -1;
  for (int y = o.height - 1; y > o.height * 3 / 4 && bar_row < 0; --y)
    for (int x = 0; x < o.width / 3; ++x)
      if (near_color(with.at(x, y), colormap_viridis(0), 4)) {
        bar_row = y;
        x_first = x;
        break;
      }
  REQUIRE(bar_row >= 0);
  int x_last = -1;
  for (int x = o.width - 1; x > o.width / 2; --x)
    if (near_color(with.at(x, bar_row), colormap_viridis(1), 4)) {
      x_last = x;
      break;
    }
  CHECK(x_last > x_first + o.width / 2);
  double prev = -1;  // luminance rises along the bar
  for (int x = x_first; x <= x_last; ++x) {
    const auto c = with.at(x, bar_row);
    const double l = luminance({c[0] / 255.0, c[1] / 255.0, c[2] / 255.0});
    CHECK(l >= prev - 1e-3);
    prev = l;
  }
  std::size_t ink = 0;  // tick labels below the bar
  for (int y = bar_row + 1; y < o.height; ++y)
    for (int x = 0; x < o.width; ++x) {
      const auto c = with.at(x, y);
      ink += c[0] < 60 && c[1] < 60 && c[2] < 60;
    }
  CHECK(ink > 40);
  // Without the bar the bottom rows are background.
  o.color_bar = false;
  const RgbImage without = render_meshes({it}, o);
  for (int y = o.height - 5; y < o.height; ++y)
    for (int x = 0; x < o.width; ++x) CHECK(without.at(x, y) == std::array<std::uint8_t, 3>{255, 255, 255});
}

TEST_CASE("render: the same bytes for 1 and 2 threads") {
  const TriMesh sphere = icosphere(3, 6), tris = random_triangles(60, 11);
  RenderItem a{&sphere, {0.9, 0.8, 0.7}, {}, {}}, b{&tris, {0.3, 0.5, 0.9}, {}, {}};
  for (std::size_t v = 0; v < sphere.num_points(); ++v) a.vertex_scalars.push_back(sphere.points[v].x);
  RenderOptions o;
  o.width = 200;
  o.height = 150;
  o.wireframe = true;
  o.threads = 1;
  const RgbImage one = render_meshes({a, b}, o);
  o.threads = 2;
  const RgbImage two = render_meshes({a, b}, o);
  CHECK(one.rgb == two.rgb);
  const Camera cam = fit_camera({&sphere, &tris}, o.view, 200, 150, 0.04).scaled(2);
  const Visibility v1 = fill_visibility({&sphere, &tris}, cam, 400, 300, 1), v2 = fill_visibility({&sphere, &tris}, cam, 400, 300, 2);
  CHECK(v1.face == v2.face);
  CHECK(v1.depth == v2.depth);
}

TEST_CASE("render_panels: one camera for all panels; a panel of a mesh beside itself is its own picture") {
  const TriMesh small = icosphere(3, 4), big = icosphere(3, 8, {30, 0, 0});
  RenderOptions o;
  o.width = 120;
  o.height = 100;
  o.view = view_preset("anterior");
  const RenderItem a{&small, {0.8, 0.8, 0.8}, {}, {}}, b{&big, {0.8, 0.8, 0.8}, {}, {}};
  const RgbImage same = render_panels({a, a}, o), alone = render_meshes({a}, o);
  REQUIRE(same.width == 240);
  REQUIRE(same.height == 100);
  for (int y = 0; y < 100; ++y)
    for (int x = 0; x < 120; ++x) {
      CHECK(same.at(x, y) == alone.at(x, y));
      CHECK(same.at(x + 120, y) == alone.at(x, y));
    }
  // Radii 4 and 8 at one scale: four times the pixels.
  o.supersample = 1;
  const RgbImage two = render_panels({a, b}, o, {"r 4", "r 8"});
  RgbImage left, right;
  left.width = right.width = 120;
  left.height = right.height = 100;
  for (int y = 0; y < 100; ++y)
    for (int x = 0; x < 120; ++x) {
      const auto l = two.at(x, y), r = two.at(x + 120, y);
      left.rgb.insert(left.rgb.end(), l.begin(), l.end());
      right.rgb.insert(right.rgb.end(), r.begin(), r.end());
    }
  const double nl = double(count_not(left, {255, 255, 255})), nr = double(count_not(right, {255, 255, 255}));
  CHECK(nr / nl == doctest::Approx(4.0).epsilon(0.08));  // titles included
  CHECK(error_of([&] { render_panels({a}, o, {"one", "two"}); }).find("titles") != std::string::npos);
}

TEST_CASE("render: clear errors for an empty mesh, a zero-size image, scalars of the wrong count, an unknown view") {
  const TriMesh empty, sphere = icosphere(1, 1);
  RenderOptions o;
  CHECK(error_of([&] { render_mesh(empty, o); }).find("nothing to draw") != std::string::npos);
  o.width = 0;
  CHECK(error_of([&] { render_mesh(sphere, o); }).find("image size") != std::string::npos);
  o.width = 100;
  o.height = -3;
  CHECK(error_of([&] { render_mesh(sphere, o); }).find("image size") != std::string::npos);
  o.height = 100;
  o.supersample = 0;
  CHECK(error_of([&] { render_mesh(sphere, o); }).find("supersampling") != std::string::npos);
  o.supersample = 2;
  RenderItem it{&sphere, {1, 1, 1}, {1.0, 2.0}, {}};
  CHECK(error_of([&] { render_meshes({it}, o); }).find("vertex scalars") != std::string::npos);
  TriMesh bad = sphere;
  bad.tri[4] = 999;
  CHECK(error_of([&] { render_mesh(bad, o); }).find("999") != std::string::npos);
  CHECK(error_of([] { view_preset("sideways"); }).find("unknown view 'sideways'") != std::string::npos);
  CHECK(error_of([] { view_from_eye({0, 0, 0}); }) != "<no error>");
  CHECK(error_of([&] { fill_visibility({&sphere}, Camera{}, 0, 10); }).find("image size") != std::string::npos);
}

TEST_CASE("vseg render: writes a PNG that decodes to the library's picture; bad options exit 2 leaving no file") {
  namespace fs = std::filesystem;
  using vseg::testing::run_vseg;
  using vseg::testing::shell_quote;
  const fs::path dir = vseg::testing::temp_path("vseg_test_surface_render");
  fs::remove_all(dir);
  fs::create_directories(dir);
  const TriMesh sphere = icosphere(3, 5, {10, 20, 30}), box = square_y(12, 0, 20, 20, 40);
  const std::string s = (dir / "sphere.stl").string(), q = (dir / "square.ply").string(), out = (dir / "out.png").string();
  write_tri_mesh(s, sphere);
  write_tri_mesh(q, box);
  const TriMesh s_read = read_tri_mesh(s), q_read = read_tri_mesh(q);
  {
    const auto r = run_vseg("render " + shell_quote(s) + " " + shell_quote(q) + " -o " + shell_quote(out) +
                            " --size 96x64 --view anterior --color red --color 0.2,0.4,0.8 --threads 2");
    CAPTURE(r.out);
    REQUIRE(r.code == 0);
    const RgbImage png = decode_rgb_png(read_file_bytes(out));
    RenderOptions o;
    o.width = 96;
    o.height = 64;
    o.view = view_preset("anterior");
    const RgbImage lib = render_meshes({RenderItem{&s_read, {0.85, 0.2, 0.2}, {}, {}}, RenderItem{&q_read, {0.2, 0.4, 0.8}, {}, {}}}, o);
    CHECK(png.width == 96);
    CHECK(png.height == 64);
    CHECK(png.rgb == lib.rgb);
  }
  {  // per-vertex scalars from a file, with the bar
    std::string text;
    for (std::size_t v = 0; v < s_read.num_points(); ++v) text += std::to_string(s_read.points[v].z) + "\n";
    write_file_atomic((dir / "z.txt").string(), text);
    const auto r = run_vseg("render " + shell_quote(s) + " -o " + shell_quote(out) + " --size 120x100 --scalars " +
                            shell_quote((dir / "z.txt").string()) + " --bar-label mm --quiet");
    CAPTURE(r.out);
    CHECK(r.code == 0);
    CHECK(decode_rgb_png(read_file_bytes(out)).width == 120);
  }
  {  // side by side: one panel of --size per mesh
    const auto r = run_vseg("render " + shell_quote(s) + " " + shell_quote(q) + " -o " + shell_quote(out) +
                            " --size 50x40 --side-by-side --title sphere --title square");
    CAPTURE(r.out);
    CHECK(r.code == 0);
    const RgbImage png = decode_rgb_png(read_file_bytes(out));
    CHECK(png.width == 100);
    CHECK(png.height == 40);
  }
  const std::string bad_out = (dir / "bad.png").string();
  write_file_atomic((dir / "three.txt").string(), "1 2 3\n");
  for (const std::string& args : std::vector<std::string>{"--size 0x10", "--size 64", "--view sideways", "--color purplish", "--color 2,0,0", "--supersample 9", "--range 3:1",
        "--crease 200", "--title x", "--side-by-side --title a --title b", "--scalars " + shell_quote((dir / "three.txt").string()), "--frobnicate"}) {
    CAPTURE(args);
    const auto r = run_vseg("render " + shell_quote(s) + " -o " + shell_quote(bad_out) + " " + args);
    CHECK(r.code == 2);
    CHECK(std::count(r.out.begin(), r.out.end(), '\n') == 1);
    CHECK(!fs::exists(bad_out));
  }
  {
    const auto r = run_vseg("render " + shell_quote((dir / "missing.stl").string()) + " -o " + shell_quote(bad_out));
    CHECK(r.code == 2);
    CHECK(r.out.find("missing.stl") != std::string::npos);
    CHECK(!fs::exists(bad_out));
    const auto r2 = run_vseg("render " + shell_quote(s) + " -o " + shell_quote((dir / "out.jpg").string()));
    CHECK(r2.code == 2);
    CHECK(!fs::exists(dir / "out.jpg"));
  }
  fs::remove_all(dir);
}
