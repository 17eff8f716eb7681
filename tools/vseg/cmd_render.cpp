// vseg render MESH... -o OUT.png [--view NAME|X,Y,Z] [--size WxH] [--color R,G,B|NAME ...]
//             [--scalars FILE ...] [--range LO:HI] [--bar-label TEXT] [--no-bar] [--wireframe]
//             [--flat] [--crease DEG] [--background R,G,B|NAME] [--supersample N] [--threads N]
//             [--side-by-side [--title TEXT ...]]
// A PNG picture of triangle surfaces (surface/render.hpp): orthographic, z-buffered, shaded
// with a headlight; back faces in a red tint. The k-th --color and the k-th --scalars go with
// the k-th mesh (default colours: bone, soft tissue, then blue, green, ...). A scalars file
// holds one number per vertex (interpolated) or per face (flat), separated by white space;
// with scalars a colour bar with ticks is drawn below the picture. --side-by-side draws each
// mesh in its own panel of --size, left to right, all at one scale and one scalar range.
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <map>
#include <string>
#include <vector>

#include "cli.hpp"
#include "core/error.hpp"
#include "core/file_util.hpp"
#include "io/mesh_io.hpp"
#include "io/png.hpp"
#include "surface/render.hpp"

namespace vseg {
namespace {

const std::map<std::string, Rgb>& named_colors() {
  static const std::map<std::string, Rgb> c{
      {"bone", {0.93, 0.89, 0.80}},   {"soft", {0.92, 0.66, 0.56}},  {"white", {1, 1, 1}},
      {"black", {0, 0, 0}},           {"grey", {0.6, 0.6, 0.6}},     {"red", {0.85, 0.2, 0.2}},
      {"green", {0.3, 0.7, 0.35}},    {"blue", {0.3, 0.5, 0.85}},    {"yellow", {0.95, 0.85, 0.3}},
      {"orange", {0.95, 0.6, 0.2}},   {"cyan", {0.3, 0.8, 0.85}},    {"magenta", {0.8, 0.35, 0.75}},
  };
  return c;
}

Rgb parse_color(const std::string& s, const std::string& what) {
  const auto& named = named_colors();
  if (auto it = named.find(s); it != named.end()) return it->second;
  if (!s.empty() && std::isalpha(static_cast<unsigned char>(s[0]))) {
    std::string all;
    for (const auto& [n, c] : named) all += (all.empty() ? "" : ", ") + n;
    throw Error(what + ": unknown colour '" + s + "' (R,G,B in [0, 1] or one of " + all + ")");
  }
  const std::vector<double> v = cli::parse_numbers(s, what);
  if (v.size() != 3) throw Error(what + ": expected R,G,B, got '" + s + "'");
  for (double c : v)
    if (!(c >= 0 && c <= 1)) throw Error(what + ": components must be in [0, 1], got '" + s + "'");
  return {v[0], v[1], v[2]};
}

std::vector<double> read_scalars(const std::string& path) {
  const std::string text = read_file_text(path);
  std::vector<double> out;
  const char* p = text.c_str();
  while (true) {
    while (*p && std::isspace(static_cast<unsigned char>(*p))) ++p;
    if (!*p) break;
    char* end = nullptr;
    const double d = std::strtod(p, &end);
    if (end == p) fail(path, "not a number at value " + std::to_string(out.size() + 1));
    out.push_back(d);
    p = end;
  }
  return out;
}

View parse_view(const std::string& s) {
  if (!s.empty() && (std::isdigit(static_cast<unsigned char>(s[0])) || s[0] == '-' || s[0] == '+' || s[0] == '.')) {
    const std::vector<double> v = cli::parse_numbers(s, "--view");
    if (v.size() != 3) throw Error("--view: expected a preset or X,Y,Z (towards the eye), got '" + s + "'");
    return view_from_eye({v[0], v[1], v[2]});
  }
  return view_preset(s);
}

int run_render(cli::Args& a) {
  std::vector<std::string> paths;
  while (auto p = a.positional_opt()) paths.push_back(*p);
  const std::string out = a.take_string("--output");
  const View view = parse_view(a.take_string("--view"));
  const std::string size_text = a.take_string("--size");
  const std::vector<double> size = cli::parse_numbers(size_text, "--size");
  std::vector<std::string> colors, scalars;
  while (auto c = a.take("--color")) colors.push_back(*c);
  while (auto s = a.take("--scalars")) scalars.push_back(*s);
  const std::string range = a.take_or("--range", "");
  const std::string bar_label = a.take_or("--bar-label", "");
  const bool no_bar = a.take_flag("--no-bar");
  const bool wireframe = a.take_flag("--wireframe");
  const bool flat = a.take_flag("--flat");
  const double crease = a.take_double("--crease");
  const Rgb background = parse_color(a.take_string("--background"), "--background");
  const long long supersample = a.take_int("--supersample");
  const long long threads = a.take_int("--threads", 0);
  const bool side_by_side = a.take_flag("--side-by-side");
  std::vector<std::string> titles;
  while (auto t = a.take("--title")) titles.push_back(*t);
  a.finish();

  if (paths.empty()) throw Error("no mesh given (vseg render MESH... -o OUT.png)");
  if (!ends_with_nocase(out, ".png")) throw Error("-o: the output must be a .png file, got '" + out + "'");
  if (size.size() != 2 || !(size[0] >= 1 && size[0] <= 16384 && size[1] >= 1 && size[1] <= 16384) ||
      size[0] != std::floor(size[0]) || size[1] != std::floor(size[1]))
    throw Error("--size: expected WxH with whole numbers 1..16384, got '" + size_text + "'");
  if (colors.size() > paths.size()) throw Error("--color given " + std::to_string(colors.size()) + " times for " + std::to_string(paths.size()) + " mesh(es)");
  if (scalars.size() > paths.size()) throw Error("--scalars given " + std::to_string(scalars.size()) + " times for " + std::to_string(paths.size()) + " mesh(es)");
  if (!titles.empty() && !side_by_side) throw Error("--title needs --side-by-side");
  if (titles.size() > paths.size()) throw Error("--title given " + std::to_string(titles.size()) + " times for " + std::to_string(paths.size()) + " mesh(es)");
  if (side_by_side && size[0] * double(paths.size()) > 16384) throw Error("--side-by-side: the panels are wider than 16384 pixels");
  if (supersample < 1 || supersample > 4) throw Error("--supersample must be 1..4");
  if (threads < 0) throw Error("--threads must be >= 0");
  if (!(crease >= 0 && crease <= 180)) throw Error("--crease must be in [0, 180] degrees");

  RenderOptions o;
  o.width = int(size[0]);
  o.height = int(size[1]);
  o.view = view;
  o.supersample = int(supersample);
  o.background = background;
  o.smooth = !flat;
  o.crease_deg = crease;
  o.wireframe = wireframe;
  o.color_bar = !no_bar;
  o.bar_label = bar_label;
  o.threads = int(threads);
  if (!range.empty()) {
    const std::vector<double> r = cli::parse_numbers(range, "--range");
    if (r.size() != 2 || !std::isfinite(r[0]) || !std::isfinite(r[1]) || !(r[0] < r[1]))
      throw Error("--range: expected LO:HI with LO < HI, got '" + range + "'");
    o.scalar_lo = r[0];
    o.scalar_hi = r[1];
  }

  const Rgb defaults[] = {named_colors().at("bone"), named_colors().at("soft"), named_colors().at("blue"),
                          named_colors().at("green"), named_colors().at("orange"), named_colors().at("magenta")};
  std::vector<TriMesh> meshes(paths.size());
  std::vector<RenderItem> items(paths.size());
  for (std::size_t k = 0; k < paths.size(); ++k) {
    meshes[k] = read_tri_mesh(paths[k]);
    if (meshes[k].num_faces() == 0) fail(paths[k], "the mesh has no faces");
    items[k].mesh = &meshes[k];
    items[k].color = k < colors.size() ? parse_color(colors[k], "--color") : defaults[k % 6];
    if (k < scalars.size()) {
      std::vector<double> s = read_scalars(scalars[k]);
      if (s.size() == meshes[k].num_points())
        items[k].vertex_scalars = std::move(s);
      else if (s.size() == meshes[k].num_faces())
        items[k].face_scalars = std::move(s);
      else
        fail(scalars[k], std::to_string(s.size()) + " values, but " + paths[k] + " has " +
                             std::to_string(meshes[k].num_points()) + " vertices and " +
                             std::to_string(meshes[k].num_faces()) + " faces");
    }
  }
  const RgbImage img = side_by_side ? render_panels(items, o, titles) : render_meshes(items, o);
  write_png(out, img.width, img.height, 3, img.rgb);
  return 0;
}

cli::Registrar reg{{
    .name = "render",
    .stage = cli::Stage::evaluation,
    .rank = 10,
    .usage = "MESH...",
    .summary = "PNG picture of triangle surfaces (z-buffer, headlight shading, colour maps)",
    .options =
        {
            cli::required("-o, --output", "FILE.png", "the picture (RGB PNG)"),
            cli::option("--view", "NAME|X,Y,Z", "iso",
                        "anterior, posterior, left, right, superior, inferior, iso, or the direction towards the eye (LPS)"),
            cli::option("--size", "WxH", "800x600", "image size in pixels"),
            cli::described("--color", "R,G,B|NAME", "bone, soft, blue, ...",
                           "colour of the k-th mesh: R,G,B in [0, 1] or bone, soft, white, grey, red, green, blue, ...")
                .repeated(),
            cli::described("--scalars", "FILE", "none", "values of the k-th mesh, one per vertex or per face, coloured by a viridis-like map")
                .repeated(),
            cli::described("--range", "LO:HI", "the scalars' min..max", "values mapped to the ends of the colour map"),
            cli::described("--bar-label", "TEXT", "none", "unit or name beside the colour bar, e.g. mm"),
            cli::flag("--no-bar", "no colour bar with scalars"),
            cli::flag("--wireframe", "draw the visible triangle edges"),
            cli::flag("--flat", "one normal per face (no interpolated normals)"),
            cli::option("--crease", "DEG", cli::num(RenderOptions{}.crease_deg), "faces meeting at more than DEG keep a sharp edge"),
            cli::option("--background", "R,G,B|NAME", "white", "background colour"),
            cli::option("--supersample", "N", cli::num(RenderOptions{}.supersample), "N x N samples per pixel (1..4)"),
            cli::described("--threads", "N", "all threads", "rendering threads; the picture is the same for every N"),
            cli::flag("--side-by-side", "one panel of --size per mesh, left to right, at one scale"),
            cli::described("--title", "TEXT", "none", "with --side-by-side: the k-th panel's title (top left)").repeated(),
        },
    .run = run_render,
}};

}  // namespace
}  // namespace vseg
