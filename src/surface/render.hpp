// A small software renderer for triangle surfaces: orthographic view, z-buffer, Lambert
// shading with a headlight, optional per-vertex or per-face scalars through a perceptual
// colour map with a colour bar, wireframe overlay, 2x2 supersampling. Pictures for the
// paper and the report (issues 14, 15) made by the project's own code; the caller writes
// the RGB buffer with io/png.hpp.
//
// The pipeline, in three passes over a sample grid of (s W) x (s H) samples (s = the
// supersampling factor), then a colour bar at final resolution:
//
// 1. Projection (orthographic). The view has a direction d (from the eye into the scene),
//    an up vector u (made orthogonal to d) and right r = d x u. With c the centre of the
//    meshes' bounding box in the view plane and k the scale in samples per mm, a point p maps
//    to the sample plane and a depth
//        sx = cx + k (p - c).r,   sy = cy - k (p - c).u,   z = (p - c).d
//    (sy grows downwards, as image rows do; larger z is farther). k fits the projected
//    bounding box into the image less a margin on each side.
//
// 2. Visibility (rasterisation, fill_visibility). For a screen triangle a, b, c the edge
//    function of the directed edge a -> b at a point q is
//        E_ab(q) = (b.x - a.x)(q.y - a.y) - (b.y - a.y)(q.x - a.x),
//    twice the signed area of the triangle a, b, q. A triangle whose area E_ab(c) is negative
//    has its last two corners swapped, so that then q is inside iff E_bc(q), E_ca(q),
//    E_ab(q) >= 0; a point exactly on an edge counts only for "top" and "left" edges, so a
//    sample centre on an edge shared by two triangles is drawn once. The barycentric
//    coordinates are the edge functions over the area,
//        l_a = E_bc(q) / A,  l_b = E_ca(q) / A,  l_c = E_ab(q) / A,   A = E_ab(c),
//    and the depth is interpolated linearly, z(q) = l_a z_a + l_b z_b + l_c z_c (exact under
//    orthographic projection). Depth test: a sample keeps the triangle of smallest z; on a
//    tie the triangle met first (mesh order, then face order) stays. The sample grid is cut
//    into bands of 16 rows; each triangle is listed, in order, in the bands its bounding box
//    overlaps and tests only the sample centres of its bounding box there. The bands run in
//    parallel, so every sample sees its triangles in the same order for any thread count.
//
// 3. Shading (per sample, of the visible triangle). The normal n is the face normal or the
//    interpolated corner normal (below); a triangle seen from behind (n.d > 0) uses -n and
//    the back-face tint instead of its colour, so open or inverted surfaces show. With the
//    light at the eye (L = -d, a headlight) the colour is
//        C = base (ambient + diffuse max(0, n.L)) + specular max(0, n.L)^shininess
//    in linear light (sRGB colours are decoded first; samples are averaged in linear light
//    and encoded back to 8-bit sRGB). base is the mesh colour, or the colour map at the
//    interpolated scalar t = (l_a s_a + l_b s_b + l_c s_c - lo) / (hi - lo) (vertex scalars)
//    or at the face's scalar (face scalars). Wireframe: the distance from the sample to the
//    edge opposite corner a is l_a h_a with h_a = A / |b - c| the triangle's height in
//    samples; samples closer than half the line width to an edge take the line colour.
//
// Corner normals (smooth shading): the normal at corner v of face f is
//    n(f, v) = normalise( sum of N_g over the faces g around v with angle(N_g, N_f) <= crease )
// with N_g = (q1 - q0) x (q2 - q0), twice the area times the unit normal, so big faces weigh
// more; an edge between faces meeting at more than the crease angle stays sharp.
//
// Colour map: viridis-like, linear in sRGB between ten samples of the published map
// (t = 0, 1/9, ..., 1); its luminance rises monotonically from dark purple to yellow.
//
// Text: a 5 x 7 bitmap font (digits, + - . , : = ( ) / % ?, a-z, A-Z, space), drawn at an
// integer scale; other characters draw as '?'.
#pragma once
#include <array>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "core/mesh.hpp"
#include "core/vec3.hpp"

namespace vseg {

using Rgb = std::array<double, 3>;  // sRGB components in [0, 1]

struct RgbImage {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;  // width*height*3, row-major, top row first (io/png.hpp layout)
  std::array<std::uint8_t, 3> at(int x, int y) const {
    const std::size_t i = 3 * (std::size_t(y) * std::size_t(width) + std::size_t(x));
    return {rgb[i], rgb[i + 1], rgb[i + 2]};
  }
};

// A view: dir from the eye into the scene, up (need not be orthogonal to dir).
struct View {
  Vec3 dir{0, 1, 0};
  Vec3 up{0, 0, 1};
};

// Presets in the LPS world frame (x to the patient's left, y posterior, z superior):
// "anterior" looks from -y towards +y with z up (the patient's left on the image's right),
// "posterior", "left" (from +x), "right" (from -x), "superior" (from +z, anterior up),
// "inferior" (from -z, anterior up), "iso" (from anterior, left and above). Throws Error
// naming the preset for any other name.
View view_preset(const std::string& name);
const std::vector<std::string>& view_preset_names();
// The view from direction `eye` (from the scene towards the eye), z up unless eye is nearly
// vertical (then anterior up). Throws Error for a zero vector.
View view_from_eye(Vec3 eye);

// The orthographic camera of pass 1 (see the header comment).
struct Camera {
  Vec3 right, up, dir;  // orthonormal, right = dir x up
  Vec3 centre;          // c, the world point at the image point (cx, cy)
  double scale = 1;     // k, image units per mm
  double cx = 0, cy = 0;
  // (sx, sy, z): image position and depth in mm.
  Vec3 project(Vec3 p) const {
    const Vec3 q = p - centre;
    return {cx + scale * dot(q, right), cy - scale * dot(q, up), dot(q, dir)};
  }
  // The same view on a grid s times finer.
  Camera scaled(int s) const;
};

// Fits the bounding box of the points used by the meshes' faces, projected on the view
// plane, into width x height (the top `top` rows and bottom `bottom` rows excluded) with
// `margin` (fraction of the smaller side) on each side. Throws Error when no mesh has a face
// or the size is not positive.
Camera fit_camera(const std::vector<const TriMesh*>& meshes, const View& view, int width, int height,
                  double margin, int top = 0, int bottom = 0);

// Pass 2's result: per sample the depth (+inf when empty) and the visible face as a global
// index (faces of mesh 0, then mesh 1, ...), NO_FACE when empty.
struct Visibility {
  static constexpr std::uint32_t NO_FACE = std::numeric_limits<std::uint32_t>::max();
  int width = 0, height = 0;
  std::vector<double> depth;
  std::vector<std::uint32_t> face;
};

// Pass 2 on a width x height grid of sample centres (x + 0.5, y + 0.5) with `camera` in
// sample units. Threads: OpenMP over bands; the same result for any thread count.
// threads: OpenMP threads, 0 = the runtime's default.
Visibility fill_visibility(const std::vector<const TriMesh*>& meshes, const Camera& camera, int width, int height,
                           int threads = 0);

// One mesh of a picture and how it is coloured.
struct RenderItem {
  const TriMesh* mesh = nullptr;
  Rgb color{0.93, 0.89, 0.80};         // base colour (sRGB)
  std::vector<double> vertex_scalars;  // empty or #V: coloured by the map, interpolated
  std::vector<double> face_scalars;    // empty or #F: coloured by the map, flat per face
};

struct RenderOptions {
  int width = 800, height = 600;  // final image, pixels
  View view = view_preset("iso");
  double margin = 0.04;           // fraction of the smaller image side on each side
  int supersample = 2;            // s: s x s samples per pixel, 1..4
  Rgb background{1, 1, 1};
  // Shading (linear light): base (ambient + diffuse max(0, n.L)) + specular max(0, n.L)^shininess.
  double ambient = 0.18, diffuse = 0.82, specular = 0.12, shininess = 40;
  bool smooth = true;             // corner normals (crease angle) instead of face normals
  double crease_deg = 45;
  Rgb back_color{0.75, 0.22, 0.22};  // the tint of triangles seen from behind
  bool wireframe = false;
  Rgb wire_color{0.10, 0.10, 0.12};
  double wire_width = 1.0;        // pixels
  // Scalar colouring: the map's range; NaN = the scalars' min / max over all items.
  double scalar_lo = std::numeric_limits<double>::quiet_NaN();
  double scalar_hi = std::numeric_limits<double>::quiet_NaN();
  Rgb nan_color{0.55, 0.55, 0.55};  // scalars that are NaN or infinite
  bool color_bar = true;          // a horizontal colour bar below the picture when scalars are given
  std::string bar_label;          // e.g. "mm", drawn to the right of the bar
  int threads = 0;                // OpenMP threads; 0 = the runtime's default
};

// The picture of several meshes (each with its colour or scalars) in one view. Throws
// Error for a bad size, supersampling or range, no face at all, scalars of the wrong count,
// or a face index beyond a mesh's points.
RgbImage render_meshes(const std::vector<RenderItem>& items, const RenderOptions& options);
RgbImage render_mesh(const TriMesh& mesh, const RenderOptions& options, Rgb color = RenderItem{}.color);
// Side by side: one panel of options.width x options.height per item, left to right, all
// with the same camera (fitted to every item's mesh, so sizes compare) and one scalar range;
// titles[k] (optional) in the top-left corner of panel k.
RgbImage render_panels(const std::vector<RenderItem>& items, const RenderOptions& options,
                       const std::vector<std::string>& titles = {});

// The colour map at t in [0, 1] (clamped; NaN gives NaN components).
Rgb colormap_viridis(double t);

// Corner normals of pass 3: 3*#F unit vectors, normal[3f + j] at corner j of face f
// (crease_deg >= 180: one normal per vertex; crease_deg <= 0: the face normals).
std::vector<Vec3> corner_normals(const TriMesh& mesh, double crease_deg);

// Tick values for an axis lo..hi: multiples of 1, 2 or 5 times a power of ten, about
// `target` of them, all within [lo, hi]; and their labels with the decimals the step needs.
std::vector<double> nice_ticks(double lo, double hi, int target);
std::string tick_label(double value, double step);

// Text in the bitmap font: width in pixels at `scale` (7*scale tall), and drawing into an
// image with the top-left corner at (x, y), clipped to the image.
int text_width(const std::string& text, int scale);
void draw_text(RgbImage& image, const std::string& text, int x, int y, int scale, std::array<std::uint8_t, 3> color);

}  // namespace vseg
