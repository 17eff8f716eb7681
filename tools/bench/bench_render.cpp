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
#include <string>

#include "bench_common.hpp"
#include "surface/icosphere.hpp"
#include "surface/render.hpp"

using namespace vseg;
using namespace vseg::bench;

namespace {

TriMesh bumpy_icosphere(int levels) {
  TriMesh m = icosphere(levels, 1);
  for (std::size_t v = 0; v < m.num_points(); ++v) {
    const Vec3 u = m.points[v];
    const double bump = 1 + 0.03 * std::sin(17 * u.x) * std::sin(13 * u.y) * std::sin(11 * u.z);
    m.points.set(v, 50 * bump * u);  // radius 50 mm
  }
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
