// The software renderer of render.hpp: projection, visibility (edge functions, barycentric
// depth, z-buffer), shading in linear light, 2x2 resolve, colour bar with a bitmap font.
#include "surface/render.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "core/error.hpp"

namespace vseg {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// ---- colour --------------------------------------------------------------------------

// sRGB transfer function (IEC 61966-2-1) and its inverse.
double srgb_to_linear(double c) { return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4); }
double linear_to_srgb(double c) {
  c = std::clamp(c, 0.0, 1.0);
  return c <= 0.0031308 ? 12.92 * c : 1.055 * std::pow(c, 1 / 2.4) - 0.055;
}
Vec3 to_linear(const Rgb& c) { return {srgb_to_linear(c[0]), srgb_to_linear(c[1]), srgb_to_linear(c[2])}; }
std::uint8_t to_byte(double srgb) { return std::uint8_t(std::lround(255 * std::clamp(srgb, 0.0, 1.0))); }
std::array<std::uint8_t, 3> encode(Vec3 lin) {
  return {to_byte(linear_to_srgb(lin.x)), to_byte(linear_to_srgb(lin.y)), to_byte(linear_to_srgb(lin.z))};
}

// Text and frame colour on a background: near-black on light ones, near-white on dark ones.
std::array<std::uint8_t, 3> ink_for(const Rgb& background) {
  const Vec3 b = to_linear(background);
  const double luminance = 0.2126 * b.x + 0.7152 * b.y + 0.0722 * b.z;
  return luminance > 0.18 ? std::array<std::uint8_t, 3>{20, 20, 20} : std::array<std::uint8_t, 3>{235, 235, 235};
}

// Font scale of the colour bar and titles: 7-pixel glyphs up to 499 pixels, then larger.
int font_scale(int width, int height) { return std::max(1, std::min(width, height) / 250); }

// The published viridis map sampled at t = 0, 1/9, ..., 1 (sRGB, 8 bit).
constexpr std::uint8_t kViridis[10][3] = {{0x44, 0x01, 0x54}, {0x48, 0x28, 0x78}, {0x3E, 0x4A, 0x89},
                                          {0x31, 0x68, 0x8E}, {0x26, 0x82, 0x8E}, {0x1F, 0x9E, 0x89},
                                          {0x35, 0xB7, 0x79}, {0x6D, 0xCD, 0x59}, {0xB4, 0xDE, 0x2C},
                                          {0xFD, 0xE7, 0x25}};

// ---- the bitmap font: 7 rows of 5 bits per glyph, bit 4 the leftmost column ------------

constexpr char kGlyphChars[] =
    "0123456789-.+ ()/%,:=?"
    "abcdefghijklmnopqrstuvwxyz"
    "ABCDEFGHIJKLMNOPQRSTUVWXYZ";
constexpr std::uint8_t kGlyphs[][7] = {
    {0x0E, 0x11, 0x13, 0x15, 0x19, 0x11, 0x0E}, {0x04, 0x0C, 0x04, 0x04, 0x04, 0x04, 0x0E},  // 0 1
    {0x0E, 0x11, 0x01, 0x02, 0x04, 0x08, 0x1F}, {0x1F, 0x02, 0x04, 0x02, 0x01, 0x11, 0x0E},  // 2 3
    {0x02, 0x06, 0x0A, 0x12, 0x1F, 0x02, 0x02}, {0x1F, 0x10, 0x1E, 0x01, 0x01, 0x11, 0x0E},  // 4 5
    {0x06, 0x08, 0x10, 0x1E, 0x11, 0x11, 0x0E}, {0x1F, 0x01, 0x02, 0x04, 0x08, 0x08, 0x08},  // 6 7
    {0x0E, 0x11, 0x11, 0x0E, 0x11, 0x11, 0x0E}, {0x0E, 0x11, 0x11, 0x0F, 0x01, 0x02, 0x0C},  // 8 9
    {0x00, 0x00, 0x00, 0x1F, 0x00, 0x00, 0x00}, {0x00, 0x00, 0x00, 0x00, 0x00, 0x0C, 0x0C},  // - .
    {0x00, 0x04, 0x04, 0x1F, 0x04, 0x04, 0x00}, {0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00},  // + space
    {0x02, 0x04, 0x08, 0x08, 0x08, 0x04, 0x02}, {0x08, 0x04, 0x02, 0x02, 0x02, 0x04, 0x08},  // ( )
    {0x00, 0x01, 0x02, 0x04, 0x08, 0x10, 0x00}, {0x18, 0x19, 0x02, 0x04, 0x08, 0x13, 0x03},  // / %
    {0x00, 0x00, 0x00, 0x00, 0x0C, 0x04, 0x08}, {0x00, 0x0C, 0x0C, 0x00, 0x0C, 0x0C, 0x00},  // , :
    {0x00, 0x00, 0x1F, 0x00, 0x1F, 0x00, 0x00}, {0x0E, 0x11, 0x01, 0x02, 0x04, 0x00, 0x04},  // = ?
    {0x00, 0x00, 0x0E, 0x01, 0x0F, 0x11, 0x0F}, {0x10, 0x10, 0x16, 0x19, 0x11, 0x11, 0x1E},  // a b
    {0x00, 0x00, 0x0E, 0x10, 0x10, 0x11, 0x0E}, {0x01, 0x01, 0x0D, 0x13, 0x11, 0x11, 0x0F},  // c d
    {0x00, 0x00, 0x0E, 0x11, 0x1F, 0x10, 0x0E}, {0x06, 0x09, 0x08, 0x1C, 0x08, 0x08, 0x08},  // e f
    {0x00, 0x00, 0x0F, 0x11, 0x0F, 0x01, 0x0E}, {0x10, 0x10, 0x16, 0x19, 0x11, 0x11, 0x11},  // g h
    {0x04, 0x00, 0x0C, 0x04, 0x04, 0x04, 0x0E}, {0x02, 0x00, 0x06, 0x02, 0x02, 0x12, 0x0C},  // i j
    {0x10, 0x10, 0x12, 0x14, 0x18, 0x14, 0x12}, {0x0C, 0x04, 0x04, 0x04, 0x04, 0x04, 0x0E},  // k l
    {0x00, 0x00, 0x1A, 0x15, 0x15, 0x11, 0x11}, {0x00, 0x00, 0x16, 0x19, 0x11, 0x11, 0x11},  // m n
    {0x00, 0x00, 0x0E, 0x11, 0x11, 0x11, 0x0E}, {0x00, 0x00, 0x1E, 0x11, 0x1E, 0x10, 0x10},  // o p
    {0x00, 0x00, 0x0D, 0x13, 0x0F, 0x01, 0x01}, {0x00, 0x00, 0x16, 0x19, 0x10, 0x10, 0x10},  // q r
    {0x00, 0x00, 0x0E, 0x10, 0x0E, 0x01, 0x1E}, {0x08, 0x08, 0x1C, 0x08, 0x08, 0x09, 0x06},  // s t
    {0x00, 0x00, 0x11, 0x11, 0x11, 0x13, 0x0D}, {0x00, 0x00, 0x11, 0x11, 0x11, 0x0A, 0x04},  // u v
    {0x00, 0x00, 0x11, 0x11, 0x15, 0x15, 0x0A}, {0x00, 0x00, 0x11, 0x0A, 0x04, 0x0A, 0x11},  // w x
    {0x00, 0x00, 0x11, 0x11, 0x0F, 0x01, 0x0E}, {0x00, 0x00, 0x1F, 0x02, 0x04, 0x08, 0x1F},  // y z
    {0x0E, 0x11, 0x11, 0x1F, 0x11, 0x11, 0x11}, {0x1E, 0x11, 0x11, 0x1E, 0x11, 0x11, 0x1E},  // A B
    {0x0E, 0x11, 0x10, 0x10, 0x10, 0x11, 0x0E}, {0x1C, 0x12, 0x11, 0x11, 0x11, 0x12, 0x1C},  // C D
    {0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x1F}, {0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x10},  // E F
    {0x0E, 0x11, 0x10, 0x17, 0x11, 0x11, 0x0F}, {0x11, 0x11, 0x11, 0x1F, 0x11, 0x11, 0x11},  // G H
    {0x0E, 0x04, 0x04, 0x04, 0x04, 0x04, 0x0E}, {0x07, 0x02, 0x02, 0x02, 0x02, 0x12, 0x0C},  // I J
    {0x11, 0x12, 0x14, 0x18, 0x14, 0x12, 0x11}, {0x10, 0x10, 0x10, 0x10, 0x10, 0x10, 0x1F},  // K L
    {0x11, 0x1B, 0x15, 0x15, 0x11, 0x11, 0x11}, {0x11, 0x11, 0x19, 0x15, 0x13, 0x11, 0x11},  // M N
    {0x0E, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0E}, {0x1E, 0x11, 0x11, 0x1E, 0x10, 0x10, 0x10},  // O P
    {0x0E, 0x11, 0x11, 0x11, 0x15, 0x12, 0x0D}, {0x1E, 0x11, 0x11, 0x1E, 0x14, 0x12, 0x11},  // Q R
    {0x0F, 0x10, 0x10, 0x0E, 0x01, 0x01, 0x1E}, {0x1F, 0x04, 0x04, 0x04, 0x04, 0x04, 0x04},  // S T
    {0x11, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0E}, {0x11, 0x11, 0x11, 0x11, 0x11, 0x0A, 0x04},  // U V
    {0x11, 0x11, 0x11, 0x15, 0x15, 0x15, 0x0A}, {0x11, 0x11, 0x0A, 0x04, 0x0A, 0x11, 0x11},  // W X
    {0x11, 0x11, 0x11, 0x0A, 0x04, 0x04, 0x04}, {0x1F, 0x01, 0x02, 0x04, 0x08, 0x10, 0x1F},  // Y Z
};
static_assert(sizeof(kGlyphs) / sizeof(kGlyphs[0]) == sizeof(kGlyphChars) - 1, "one glyph per character");

const std::uint8_t* glyph(char ch) {
  const std::string chars(kGlyphChars);
  std::size_t i = chars.find(ch);
  if (i == std::string::npos) i = chars.find('?');
  return kGlyphs[i];
}

// ---- pass 2: the rasteriser ------------------------------------------------------------

struct P2 {
  double x, y, z;
};

// E_ab(q) = (b.x - a.x)(q.y - a.y) - (b.y - a.y)(q.x - a.x): twice the signed area of a, b, q.
inline double edge_function(const P2& a, const P2& b, double qx, double qy) {
  return (b.x - a.x) * (qy - a.y) - (b.y - a.y) * (qx - a.x);
}

// With the corners ordered so that E_ab(c) > 0 (clockwise on screen, since y points down),
// the triangle's left edges go up (dy < 0) and its top edges are horizontal going right.
inline bool top_left(const P2& a, const P2& b) { return b.y < a.y || (b.y == a.y && b.x > a.x); }

inline bool covers(double e, bool is_top_left) { return e > 0 || (e == 0 && is_top_left); }

// Rasterises one triangle into rows [row0, row1) of the depth / face buffers.
void rasterize_triangle(P2 a, P2 b, P2 c, std::uint32_t id, int width, int row0, int row1, std::vector<double>& depth,
                        std::vector<std::uint32_t>& face) {
  double area = edge_function(a, b, c.x, c.y);
  if (area == 0) return;  // edge-on: covers no sample centre
  if (area < 0) {
    std::swap(b, c);
    area = -area;
  }
  const bool tl_bc = top_left(b, c), tl_ca = top_left(c, a), tl_ab = top_left(a, b);
  // Sample centres (x + 0.5, y + 0.5) inside the triangle's bounding box.
  const int x0 = std::max(0, int(std::ceil(std::min({a.x, b.x, c.x}) - 0.5)));
  const int x1 = std::min(width - 1, int(std::floor(std::max({a.x, b.x, c.x}) - 0.5)));
  const int y0 = std::max(row0, int(std::ceil(std::min({a.y, b.y, c.y}) - 0.5)));
  const int y1 = std::min(row1 - 1, int(std::floor(std::max({a.y, b.y, c.y}) - 0.5)));
  for (int y = y0; y <= y1; ++y) {
    const double qy = y + 0.5;
    for (int x = x0; x <= x1; ++x) {
      const double qx = x + 0.5;
      const double w_a = edge_function(b, c, qx, qy);  // l_a * A
      const double w_b = edge_function(c, a, qx, qy);  // l_b * A
      const double w_c = edge_function(a, b, qx, qy);  // l_c * A
      if (!covers(w_a, tl_bc) || !covers(w_b, tl_ca) || !covers(w_c, tl_ab)) continue;
      const double z = (w_a * a.z + w_b * b.z + w_c * c.z) / area;
      const std::size_t i = std::size_t(y) * std::size_t(width) + std::size_t(x);
      if (z < depth[i]) {  // the depth test; ties keep the triangle met first
        depth[i] = z;
        face[i] = id;
      }
    }
  }
}

int thread_count(int threads) { return threads > 0 ? threads : omp_get_max_threads(); }

void check_faces(const std::vector<const TriMesh*>& meshes) {
  for (std::size_t m = 0; m < meshes.size(); ++m) {
    const TriMesh& mesh = *meshes[m];
    if (mesh.tri.size() % 3 != 0) throw Error("render: mesh " + std::to_string(m) + " has a partial triangle");
    for (std::size_t k = 0; k < mesh.tri.size(); ++k)
      if (mesh.tri[k] >= mesh.num_points())
        throw Error("render: mesh " + std::to_string(m) + " face " + std::to_string(k / 3) + " refers to point " +
                    std::to_string(mesh.tri[k]) + " of " + std::to_string(mesh.num_points()));
  }
}

struct Projected {
  std::vector<std::vector<P2>> points;  // per mesh, per point
  std::vector<std::uint32_t> offset;    // global face index of each mesh's face 0, then the total
};

Projected project_all(const std::vector<const TriMesh*>& meshes, const Camera& cam) {
  Projected p;
  p.points.resize(meshes.size());
  p.offset.push_back(0);
  for (std::size_t m = 0; m < meshes.size(); ++m) {
    const TriMesh& mesh = *meshes[m];
    auto& q = p.points[m];
    q.resize(mesh.num_points());
    for (std::size_t v = 0; v < q.size(); ++v) {
      const Vec3 s = cam.project(mesh.points[v]);
      q[v] = {s.x, s.y, s.z};
    }
    const std::uint64_t total = std::uint64_t(p.offset.back()) + mesh.num_faces();
    if (total >= Visibility::NO_FACE) throw Error("render: more than 2^32 - 2 faces");
    p.offset.push_back(std::uint32_t(total));
  }
  return p;
}

// ---- pass 3 helpers --------------------------------------------------------------------

struct ItemData {
  std::vector<Vec3> face_normal;    // unit, #F
  std::vector<Vec3> corner_normal;  // 3*#F when smooth
  Vec3 color_lin;
};


}  // namespace

// ---- views and camera -------------------------------------------------------------------

const std::vector<std::string>& view_preset_names() {
  static const std::vector<std::string> names{"anterior", "posterior", "left", "right", "superior", "inferior", "iso"};
  return names;
}

View view_preset(const std::string& name) {
  const Vec3 up_z{0, 0, 1}, anterior_up{0, -1, 0};
  if (name == "anterior") return {{0, 1, 0}, up_z};
  if (name == "posterior") return {{0, -1, 0}, up_z};
  if (name == "left") return {{-1, 0, 0}, up_z};
  if (name == "right") return {{1, 0, 0}, up_z};
  if (name == "superior") return {{0, 0, -1}, anterior_up};
  if (name == "inferior") return {{0, 0, 1}, anterior_up};
  if (name == "iso") return view_from_eye({0.6, -1.0, 0.55});  // anterior, left, above
  std::string all;
  for (const auto& n : view_preset_names()) all += (all.empty() ? "" : ", ") + n;
  throw Error("unknown view '" + name + "' (one of " + all + ")");
}

View view_from_eye(Vec3 eye) {
  const double n = norm(eye);
  if (!(n > 0) || !std::isfinite(n)) throw Error("view direction must be a non-zero finite vector");
  const Vec3 d = -(eye / n);
  const Vec3 up = std::abs(d.z) > 0.99 ? Vec3{0, -1, 0} : Vec3{0, 0, 1};
  return {d, up};
}

Camera Camera::scaled(int s) const {
  Camera c = *this;
  c.scale *= s;
  c.cx *= s;
  c.cy *= s;
  return c;
}

Camera fit_camera(const std::vector<const TriMesh*>& meshes, const View& view, int width, int height, double margin,
                  int top, int bottom) {
  if (width <= 0 || height <= 0) throw Error("render: image size must be positive, got " + std::to_string(width) + "x" + std::to_string(height));
  const int avail = height - top - bottom;
  if (avail <= 0) throw Error("render: no rows left for the picture");
  if (!(margin >= 0 && margin < 0.5)) throw Error("render: margin must be in [0, 0.5)");
  Camera cam;
  cam.dir = normalized(view.dir);
  Vec3 up = view.up - dot(view.up, cam.dir) * cam.dir;  // Gram-Schmidt
  if (!(norm(cam.dir) > 0) || !(norm(up) > 1e-9)) throw Error("render: view direction and up vector must be independent");
  cam.up = normalized(up);
  cam.right = cross(cam.dir, cam.up);
  double lo[3] = {kInf, kInf, kInf}, hi[3] = {-kInf, -kInf, -kInf};
  for (const TriMesh* m : meshes)
    for (std::uint32_t v : m->tri) {
      if (v >= m->num_points()) throw Error("render: a face refers to a point beyond the mesh's points");
      const Vec3 p = m->points[v];
      const double c[3] = {dot(p, cam.right), dot(p, cam.up), dot(p, cam.dir)};
      for (int k = 0; k < 3; ++k) {
        lo[k] = std::min(lo[k], c[k]);
        hi[k] = std::max(hi[k], c[k]);
      }
    }
  if (!(lo[0] <= hi[0])) throw Error("render: nothing to draw (no faces)");
  if (!std::isfinite(lo[0] + hi[0] + lo[1] + hi[1] + lo[2] + hi[2])) throw Error("render: a point is not finite");
  const double m = margin * std::min(width, avail);
  const double du = hi[0] - lo[0], dv = hi[1] - lo[1];
  const double sx = du > 0 ? (width - 2 * m) / du : kInf, sy = dv > 0 ? (avail - 2 * m) / dv : kInf;
  cam.scale = std::min(sx, sy);
  if (!std::isfinite(cam.scale)) cam.scale = 1;  // everything projects to one point
  cam.centre = 0.5 * (lo[0] + hi[0]) * cam.right + 0.5 * (lo[1] + hi[1]) * cam.up + 0.5 * (lo[2] + hi[2]) * cam.dir;
  cam.cx = 0.5 * width;
  cam.cy = top + 0.5 * avail;
  return cam;
}

// ---- pass 2 -----------------------------------------------------------------------------

Visibility fill_visibility(const std::vector<const TriMesh*>& meshes, const Camera& camera, int width, int height,
                           int threads) {
  if (width <= 0 || height <= 0) throw Error("render: image size must be positive");
  check_faces(meshes);
  Visibility vis;
  vis.width = width;
  vis.height = height;
  const std::size_t n = std::size_t(width) * std::size_t(height);
  vis.depth.assign(n, kInf);
  vis.face.assign(n, Visibility::NO_FACE);
  const Projected proj = project_all(meshes, camera);

  // Bin the triangles by bands of rows, in global face order.
  constexpr int kBand = 16;
  const int bands = (height + kBand - 1) / kBand;
  std::vector<std::vector<std::uint32_t>> binned(std::size_t(bands), std::vector<std::uint32_t>{});
  std::vector<std::uint32_t> mesh_of;  // per global face
  mesh_of.reserve(proj.offset.back());
  for (std::size_t m = 0; m < meshes.size(); ++m) {
    const TriMesh& mesh = *meshes[m];
    const auto& q = proj.points[m];
    for (std::size_t f = 0; f < mesh.num_faces(); ++f) {
      mesh_of.push_back(std::uint32_t(m));
      const P2 &a = q[mesh.tri[3 * f]], &b = q[mesh.tri[3 * f + 1]], &c = q[mesh.tri[3 * f + 2]];
      const double ylo = std::min({a.y, b.y, c.y}), yhi = std::max({a.y, b.y, c.y});
      const double xlo = std::min({a.x, b.x, c.x}), xhi = std::max({a.x, b.x, c.x});
      if (!(yhi >= 0.5 && ylo <= height - 0.5 && xhi >= 0.5 && xlo <= width - 0.5)) continue;  // off screen or NaN
      const int r0 = std::max(0, int(std::ceil(ylo - 0.5))), r1 = std::min(height - 1, int(std::floor(yhi - 0.5)));
      for (int b_ = r0 / kBand; b_ <= r1 / kBand && r0 <= r1; ++b_)
        binned[std::size_t(b_)].push_back(proj.offset[m] + std::uint32_t(f));
    }
  }
#pragma omp parallel for schedule(dynamic, 1) num_threads(thread_count(threads))
  for (int b_ = 0; b_ < bands; ++b_) {
    const int row0 = b_ * kBand, row1 = std::min(height, row0 + kBand);
    for (std::uint32_t g : binned[std::size_t(b_)]) {
      const std::size_t m = mesh_of[g], f = g - proj.offset[m];
      const TriMesh& mesh = *meshes[m];
      const auto& q = proj.points[m];
      rasterize_triangle(q[mesh.tri[3 * f]], q[mesh.tri[3 * f + 1]], q[mesh.tri[3 * f + 2]], g, width, row0, row1,
                         vis.depth, vis.face);
    }
  }
  return vis;
}

// ---- normals ----------------------------------------------------------------------------

std::vector<Vec3> corner_normals(const TriMesh& mesh, double crease_deg) {
  const std::size_t nf = mesh.num_faces(), nv = mesh.num_points();
  std::vector<Vec3> area_normal(nf), unit(nf);
  for (std::size_t f = 0; f < nf; ++f) {
    const Vec3 p0 = mesh.points[mesh.tri[3 * f]], p1 = mesh.points[mesh.tri[3 * f + 1]], p2 = mesh.points[mesh.tri[3 * f + 2]];
    area_normal[f] = cross(p1 - p0, p2 - p0);  // N_f: twice the area times the unit normal
    unit[f] = normalized(area_normal[f]);
  }
  std::vector<Vec3> out(3 * nf);
  if (crease_deg <= 0) {
    for (std::size_t f = 0; f < nf; ++f) out[3 * f] = out[3 * f + 1] = out[3 * f + 2] = unit[f];
    return out;
  }
  // Faces around each vertex (CSR).
  std::vector<std::uint32_t> start(nv + 1, 0), around(3 * nf);
  for (std::uint32_t v : mesh.tri) ++start[v + 1];
  for (std::size_t v = 0; v < nv; ++v) start[v + 1] += start[v];
  std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
  for (std::size_t k = 0; k < 3 * nf; ++k) around[fill[mesh.tri[k]]++] = std::uint32_t(k / 3);
  const double cos_crease = crease_deg >= 180 ? -2.0 : std::cos(crease_deg * M_PI / 180);
#pragma omp parallel for schedule(static)
  for (std::ptrdiff_t f = 0; f < std::ptrdiff_t(nf); ++f)
    for (int j = 0; j < 3; ++j) {
      const std::uint32_t v = mesh.tri[3 * std::size_t(f) + std::size_t(j)];
      Vec3 sum{0, 0, 0};
      for (std::uint32_t k = start[v]; k < start[v + 1]; ++k) {  // in face order: deterministic sums
        const std::uint32_t g = around[k];
        if (dot(unit[g], unit[std::size_t(f)]) >= cos_crease) sum += area_normal[g];
      }
      const Vec3 n = normalized(sum);
      out[3 * std::size_t(f) + std::size_t(j)] = norm(n) > 0 ? n : unit[std::size_t(f)];
    }
  return out;
}

// ---- colour map, ticks, text ---------------------------------------------------------------

Rgb colormap_viridis(double t) {
  if (std::isnan(t)) return {t, t, t};
  t = std::clamp(t, 0.0, 1.0) * 9;
  const int i = std::min(int(t), 8);
  const double u = t - i;
  Rgb c;
  for (int k = 0; k < 3; ++k) c[std::size_t(k)] = ((1 - u) * kViridis[i][k] + u * kViridis[i + 1][k]) / 255.0;
  return c;
}

std::vector<double> nice_ticks(double lo, double hi, int target) {
  std::vector<double> ticks;
  if (!(hi > lo) || !std::isfinite(hi - lo) || target < 1) return ticks;
  const double raw = (hi - lo) / target, p = std::pow(10.0, std::floor(std::log10(raw)));
  double step = 10 * p;
  for (double m : {1.0, 2.0, 5.0})
    if (m * p >= raw) {
      step = m * p;
      break;
    }
  const double eps = 1e-9 * step;
  for (double k = std::ceil((lo - eps) / step); k * step <= hi + eps; k += 1) ticks.push_back(k * step);
  return ticks;
}

std::string tick_label(double value, double step) {
  const int decimals = step > 0 ? std::max(0, int(-std::floor(std::log10(step) + 1e-9))) : 0;
  if (std::abs(value) < 1e-9 * std::max(step, 1e-300)) value = 0;  // no "-0"
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, value);
  return buf;
}

int text_width(const std::string& text, int scale) {
  return text.empty() ? 0 : (6 * int(text.size()) - 1) * scale;
}

void draw_text(RgbImage& image, const std::string& text, int x, int y, int scale, std::array<std::uint8_t, 3> color) {
  for (std::size_t c = 0; c < text.size(); ++c) {
    const std::uint8_t* g = glyph(text[c]);
    const int gx = x + 6 * scale * int(c);
    for (int row = 0; row < 7; ++row)
      for (int col = 0; col < 5; ++col) {
        if (!(g[row] & (0x10 >> col))) continue;
        for (int dy = 0; dy < scale; ++dy)
          for (int dx = 0; dx < scale; ++dx) {
            const int px = gx + col * scale + dx, py = y + row * scale + dy;
            if (px < 0 || py < 0 || px >= image.width || py >= image.height) continue;
            const std::size_t i = 3 * (std::size_t(py) * std::size_t(image.width) + std::size_t(px));
            std::copy(color.begin(), color.end(), image.rgb.begin() + std::ptrdiff_t(i));
          }
      }
  }
}

// ---- the whole picture ------------------------------------------------------------------------

namespace {

// The picture of `items`, with the camera fitted to `fit` (the items' meshes, or more).
RgbImage render_fitted(const std::vector<RenderItem>& items, const RenderOptions& o, const std::vector<const TriMesh*>& fit) {
  if (o.width <= 0 || o.height <= 0 || o.width > 16384 || o.height > 16384)
    throw Error("render: image size must be 1..16384 pixels a side, got " + std::to_string(o.width) + "x" +
                std::to_string(o.height));
  if (o.supersample < 1 || o.supersample > 4) throw Error("render: supersampling must be 1..4");
  if (items.empty()) throw Error("render: no mesh to draw");
  std::vector<const TriMesh*> meshes;
  bool any_scalars = false;
  double lo = kInf, hi = -kInf;
  for (std::size_t m = 0; m < items.size(); ++m) {
    const RenderItem& it = items[m];
    if (!it.mesh) throw Error("render: item " + std::to_string(m) + " has no mesh");
    meshes.push_back(it.mesh);
    if (!it.vertex_scalars.empty() && it.vertex_scalars.size() != it.mesh->num_points())
      throw Error("render: mesh " + std::to_string(m) + " has " + std::to_string(it.mesh->num_points()) + " points but " +
                  std::to_string(it.vertex_scalars.size()) + " vertex scalars");
    if (!it.face_scalars.empty() && it.face_scalars.size() != it.mesh->num_faces())
      throw Error("render: mesh " + std::to_string(m) + " has " + std::to_string(it.mesh->num_faces()) + " faces but " +
                  std::to_string(it.face_scalars.size()) + " face scalars");
    for (const auto* s : {&it.vertex_scalars, &it.face_scalars})
      for (double v : *s)
        if (std::isfinite(v)) {
          lo = std::min(lo, v);
          hi = std::max(hi, v);
        }
    any_scalars = any_scalars || !it.vertex_scalars.empty() || !it.face_scalars.empty();
  }
  check_faces(meshes);
  if (!std::isnan(o.scalar_lo)) lo = o.scalar_lo;
  if (!std::isnan(o.scalar_hi)) hi = o.scalar_hi;
  if (any_scalars) {
    if (!std::isfinite(lo) || !std::isfinite(hi)) lo = 0, hi = 1;  // no finite scalar at all
    if (lo > hi) throw Error("render: scalar range lo > hi");
    if (lo == hi) lo -= 0.5, hi += 0.5;
  }
  const int W = o.width, H = o.height, s = o.supersample;

  // Layout of the colour bar strip (final pixels): pad, bar, tick, gap, labels, pad.
  const bool bar = any_scalars && o.color_bar;
  const int fs = font_scale(W, H);
  const int pad = 5 * fs, bar_h = 10 * fs, tick_len = 3 * fs, gap = 2 * fs, text_h = 7 * fs;
  const int strip = bar ? pad + bar_h + tick_len + gap + text_h + pad : 0;
  if (bar && strip >= H / 2) throw Error("render: image too small for a colour bar (use no bar or a larger size)");

  check_faces(fit);
  const Camera cam = fit_camera(fit, o.view, W, H, o.margin, 0, strip);
  const Camera scam = cam.scaled(s);
  const int SW = W * s, SH = H * s;
  const Visibility vis = fill_visibility(meshes, scam, SW, SH, o.threads);
  const Projected proj = project_all(meshes, scam);

  // Per-item shading data.
  std::vector<ItemData> data(items.size());
  for (std::size_t m = 0; m < items.size(); ++m) {
    const TriMesh& mesh = *items[m].mesh;
    data[m].face_normal = corner_normals(mesh, 0);
    std::vector<Vec3> fn(mesh.num_faces());
    for (std::size_t f = 0; f < mesh.num_faces(); ++f) fn[f] = data[m].face_normal[3 * f];
    data[m].face_normal = std::move(fn);
    if (o.smooth) data[m].corner_normal = corner_normals(mesh, o.crease_deg);
    data[m].color_lin = to_linear(items[m].color);
  }
  const Vec3 L = -scam.dir;  // the headlight
  const Vec3 back_lin = to_linear(o.back_color), wire_lin = to_linear(o.wire_color), bg_lin = to_linear(o.background),
             nan_lin = to_linear(o.nan_color);
  const double half_wire = 0.5 * o.wire_width * s;

  auto map_color = [&](double value) {
    if (!std::isfinite(value)) return nan_lin;
    return to_linear(colormap_viridis((value - lo) / (hi - lo)));
  };
  // The colour of one sample (pass 3), in linear light.
  auto shade = [&](int sx, int sy) -> Vec3 {
    const std::uint32_t g = vis.face[std::size_t(sy) * std::size_t(SW) + std::size_t(sx)];
    if (g == Visibility::NO_FACE) return bg_lin;
    const std::size_t m = std::size_t(std::upper_bound(proj.offset.begin(), proj.offset.end(), g) - proj.offset.begin()) - 1;
    const std::size_t f = g - proj.offset[m];
    const TriMesh& mesh = *items[m].mesh;
    const std::uint32_t i0 = mesh.tri[3 * f], i1 = mesh.tri[3 * f + 1], i2 = mesh.tri[3 * f + 2];
    const P2 &a = proj.points[m][i0], &b = proj.points[m][i1], &c = proj.points[m][i2];
    const double qx = sx + 0.5, qy = sy + 0.5;
    const double A = edge_function(a, b, c.x, c.y);  // signed; the barycentrics do not depend on the sign
    const double la = edge_function(b, c, qx, qy) / A, lb = edge_function(c, a, qx, qy) / A, lc = 1 - la - lb;
    const Vec3 N = data[m].face_normal[f];
    const bool front = dot(N, scam.dir) <= 0;
    Vec3 n = N;
    if (o.smooth) {
      const auto& cn = data[m].corner_normal;
      const Vec3 ni = normalized(la * cn[3 * f] + lb * cn[3 * f + 1] + lc * cn[3 * f + 2]);
      if (norm(ni) > 0) n = ni;
    }
    Vec3 base;
    if (!front) {
      n = -n;
      base = back_lin;
    } else if (!items[m].face_scalars.empty()) {
      base = map_color(items[m].face_scalars[f]);
    } else if (!items[m].vertex_scalars.empty()) {
      const auto& vs = items[m].vertex_scalars;
      base = map_color(la * vs[i0] + lb * vs[i1] + lc * vs[i2]);
    } else {
      base = data[m].color_lin;
    }
    const double ndl = std::max(0.0, dot(n, L));
    const double spec = o.specular > 0 ? o.specular * std::pow(ndl, o.shininess) : 0.0;
    Vec3 col = (o.ambient + o.diffuse * ndl) * base + Vec3{spec, spec, spec};
    if (o.wireframe) {
      // Distance to the edge opposite a corner = its barycentric times the corner's height.
      const double absA = std::abs(A);
      const double da = std::abs(la) * absA / std::hypot(b.x - c.x, b.y - c.y);
      const double db = std::abs(lb) * absA / std::hypot(c.x - a.x, c.y - a.y);
      const double dc = std::abs(lc) * absA / std::hypot(a.x - b.x, a.y - b.y);
      if (std::min({da, db, dc}) < half_wire) col = wire_lin;
    }
    return col;
  };

  RgbImage img;
  img.width = W;
  img.height = H;
  img.rgb.assign(std::size_t(W) * std::size_t(H) * 3, 0);
  // Resolve: each pixel is the mean of its s x s samples, in linear light.
#pragma omp parallel for schedule(dynamic, 4) num_threads(thread_count(o.threads))
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      Vec3 sum{0, 0, 0};
      for (int j = 0; j < s; ++j)
        for (int i = 0; i < s; ++i) sum += shade(x * s + i, y * s + j);
      const auto px = encode(sum / double(s * s));
      std::copy(px.begin(), px.end(), img.rgb.begin() + std::ptrdiff_t(3 * (std::size_t(y) * std::size_t(W) + std::size_t(x))));
    }

  if (bar) {
    const std::array<std::uint8_t, 3> ink = ink_for(o.background);
    const int label_w = o.bar_label.empty() ? 0 : text_width(o.bar_label, fs) + 8 * fs;
    const int x0 = std::max(W / 10, 2 * fs), x1 = std::max(x0 + 2, W - std::max(W / 10, 2 * fs) - label_w);
    const int y0 = H - strip + pad, y1 = y0 + bar_h;
    auto put = [&](int x, int y, std::array<std::uint8_t, 3> c) {
      if (x < 0 || y < 0 || x >= W || y >= H) return;
      std::copy(c.begin(), c.end(), img.rgb.begin() + std::ptrdiff_t(3 * (std::size_t(y) * std::size_t(W) + std::size_t(x))));
    };
    for (int x = x0; x < x1; ++x) {
      const Rgb c = colormap_viridis((x - x0 + 0.5) / double(x1 - x0));
      for (int y = y0; y < y1; ++y) put(x, y, {to_byte(c[0]), to_byte(c[1]), to_byte(c[2])});
    }
    for (int x = x0 - 1; x <= x1; ++x) put(x, y0 - 1, ink), put(x, y1, ink);  // frame
    for (int y = y0 - 1; y <= y1; ++y) put(x0 - 1, y, ink), put(x1, y, ink);
    const std::vector<double> ticks = nice_ticks(lo, hi, std::clamp((x1 - x0) / (40 * fs), 2, 6));
    const double step = ticks.size() > 1 ? ticks[1] - ticks[0] : hi - lo;
    for (double t : ticks) {
      const int x = x0 + int(std::lround((t - lo) / (hi - lo) * (x1 - x0 - 1)));
      for (int y = y1 + 1; y <= y1 + tick_len; ++y)
        for (int w = 0; w < fs; ++w) put(x + w - fs / 2, y, ink);
      const std::string label = tick_label(t, step);
      const int tw = text_width(label, fs);
      const int tx = std::clamp(x - tw / 2, 0, std::max(0, W - tw));
      draw_text(img, label, tx, y1 + tick_len + gap + 1, fs, ink);
    }
    if (!o.bar_label.empty()) draw_text(img, o.bar_label, x1 + 6 * fs, y0 + (bar_h - text_h) / 2, fs, ink);
  }
  return img;
}

}  // namespace

RgbImage render_meshes(const std::vector<RenderItem>& items, const RenderOptions& o) {
  std::vector<const TriMesh*> fit;
  for (const RenderItem& it : items) fit.push_back(it.mesh);
  return render_fitted(items, o, fit);
}

RgbImage render_panels(const std::vector<RenderItem>& items, const RenderOptions& o, const std::vector<std::string>& titles) {
  if (items.empty()) throw Error("render: no mesh to draw");
  if (o.width <= 0 || o.height <= 0) throw Error("render: image size must be positive");
  if (titles.size() > items.size()) throw Error("render: more titles than panels");
  std::vector<const TriMesh*> fit;
  for (const RenderItem& it : items) {
    if (!it.mesh) throw Error("render: an item has no mesh");
    fit.push_back(it.mesh);
  }
  // One scalar range for all panels, so that equal colours mean equal values.
  RenderOptions po = o;
  double lo = INFINITY, hi = -INFINITY;
  for (const RenderItem& it : items)
    for (const auto* sc : {&it.vertex_scalars, &it.face_scalars})
      for (double v : *sc)
        if (std::isfinite(v)) lo = std::min(lo, v), hi = std::max(hi, v);
  if (std::isnan(po.scalar_lo) && std::isfinite(lo)) po.scalar_lo = lo;
  if (std::isnan(po.scalar_hi) && std::isfinite(hi)) po.scalar_hi = hi;
  RgbImage out;
  out.width = o.width * int(items.size());
  out.height = o.height;
  if (out.width > 16384) throw Error("render: the panels are wider than 16384 pixels");
  out.rgb.assign(std::size_t(out.width) * std::size_t(out.height) * 3, 0);
  const std::array<std::uint8_t, 3> ink = ink_for(o.background);
  for (std::size_t k = 0; k < items.size(); ++k) {
    RgbImage panel = render_fitted({items[k]}, po, fit);
    if (k < titles.size()) {
      const int fs = font_scale(o.width, o.height);
      draw_text(panel, titles[k], 4 * fs, 4 * fs, fs, ink);
    }
    for (int y = 0; y < o.height; ++y)
      std::copy(panel.rgb.begin() + std::ptrdiff_t(3 * std::size_t(y) * std::size_t(o.width)),
                panel.rgb.begin() + std::ptrdiff_t(3 * std::size_t(y + 1) * std::size_t(o.width)),
                out.rgb.begin() + std::ptrdiff_t(3 * (std::size_t(y) * std::size_t(out.width) + k * std::size_t(o.width))));
  }
  return out;
}

RgbImage render_mesh(const TriMesh& mesh, const RenderOptions& options, Rgb color) {
  RenderItem it;
  it.mesh = &mesh;
  it.color = color;
  return render_meshes({it}, options);
}

}  // namespace vseg
