// Benchmark of the software renderer (surface/render.hpp): a bumpy icosphere (level 7,
// 327680 faces; --quick: level 5) drawn at 1600x1200 with 2x2 supersampling (--quick:
// 800x600), smooth shading and vertex scalars, with 1 and 2 threads: pass 2 alone
// (fill_visibility) and the whole picture; also checks that the bytes do not depend on the
// thread count.
//
//   build/bin/bench_render [--quick] [--runs N]
#include <omp.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <string>

#include "bench_common.hpp"
#include "surface/render.hpp"

using namespace vseg;
using namespace vseg::bench;

namespace {

TriMesh bumpy_icosphere(int levels) {
  const double t = (1 + std::sqrt(5.0)) / 2;
  std::vector<Vec3> v = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
                         {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  std::vector<std::uint32_t> f = {0, 11, 5, 0, 5,  1,  0, 1, 7, 0, 7,  10, 0, 10, 11, 1, 5, 9, 5, 11,
                                  4, 11, 10, 2, 10, 7, 6, 7, 1, 8, 3,  9,  4, 3,  4,  2, 3, 2, 6, 3,
                                  6, 8,  3,  8, 9,  4, 9, 5, 2, 4, 11, 6,  2, 10, 8,  6, 7, 9, 8, 1};
  for (int l = 0; l < levels; ++l) {
    std::map<std::pair<std::uint32_t, std::uint32_t>, std::uint32_t> mid;
    auto midpoint = [&](std::uint32_t a, std::uint32_t b) {
      const auto key = std::minmax(a, b);
      if (auto it = mid.find(key); it != mid.end()) return it->second;
      v.push_back(0.5 * (v[a] + v[b]));
      return mid[key] = std::uint32_t(v.size() - 1);
    };
    std::vector<std::uint32_t> g;
    for (std::size_t k = 0; k < f.size(); k += 3) {
      const std::uint32_t a = f[k], b = f[k + 1], c = f[k + 2];
      const std::uint32_t ab = midpoint(a, b), bc = midpoint(b, c), ca = midpoint(c, a);
      g.insert(g.end(), {a, ab, ca, b, bc, ab, c, ca, bc, ab, bc, ca});
    }
    f = std::move(g);
  }
  TriMesh m;
  for (const Vec3& p : v) {
    const Vec3 u = normalized(p);
    const double bump = 1 + 0.03 * std::sin(17 * u.x) * std::sin(13 * u.y) * std::sin(11 * u.z);
    m.points.push_back(50 * bump * u);  // radius 50 mm
  }
  m.tri = std::move(f);
  return m;
}

}  // namespace

int main(int argc, char** argv) {
  const bool quick = has_arg(argc, argv, "--quick");
  int runs = quick ? 3 : 5;
  for (int i = 1; i + 1 < argc; ++i)
    if (std::string(argv[i]) == "--runs") runs = std::max(1, std::atoi(argv[i + 1]));
  const int levels = quick ? 5 : 7, W = quick ? 800 : 1600, H = quick ? 600 : 1200;
  const TriMesh mesh = bumpy_icosphere(levels);
  RenderItem item;
  item.mesh = &mesh;
  for (std::size_t v = 0; v < mesh.num_points(); ++v) item.vertex_scalars.push_back(norm(mesh.points[v]));
  RenderOptions o;
  o.width = W;
  o.height = H;
  const std::string input = "bumpy_icosphere_" + std::to_string(mesh.num_faces()) + "f_" + std::to_string(W) + "x" +
                            std::to_string(H) + "_ss" + std::to_string(o.supersample);
  std::printf("bench_render: %zu faces, %dx%d pixels, %dx%d samples, %d runs, load: %s\n", mesh.num_faces(), W, H,
              W * o.supersample, H * o.supersample, runs, shell_line("cut -d' ' -f1-3 /proc/loadavg").c_str());
  print_csv_header();
  std::vector<std::uint8_t> first;
  bool same = true;
  for (int threads : {1, 2}) {
    o.threads = threads;
    const Camera cam = fit_camera({&mesh}, o.view, W, H, o.margin).scaled(o.supersample);
    const Timing tv = time_runs(runs, 1, [&] {
      const Visibility vis = fill_visibility({&mesh}, cam, W * o.supersample, H * o.supersample, threads);
      if (vis.face.empty()) std::abort();
    });
    CsvRow("bench_render", "fill_visibility", input, long(mesh.num_faces()), threads).print(tv.median);
    RgbImage img;
    const Timing tr = time_runs(runs, 1, [&] { img = render_meshes({item}, o); });
    CsvRow("bench_render", "render_meshes", input, long(mesh.num_faces()), threads).print(tr.median);
    if (first.empty()) first = img.rgb;
    else same = same && first == img.rgb;
  }
  std::printf("same bytes for 1 and 2 threads: %s\n", same ? "yes" : "NO");
  return same ? 0 : 1;
}
