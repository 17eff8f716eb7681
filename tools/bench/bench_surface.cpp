// Benchmarks of src/surface: marching cubes (vs VTK's vtkFlyingEdges3D when python3-vtk9 is
// installed), Metro-style distance, quadric decimation.
//
//   build/bin/bench_surface [--quick] [--runs N]
#include <omp.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>

#include "bench_common.hpp"
#include "surface/decimate.hpp"
#include "surface/marching_cubes.hpp"
#include "surface/surface_distance.hpp"

using namespace vseg;
using namespace vseg::bench;

namespace {

Volume<float> ellipsoid(int nx, int ny, int nz) {
  Volume<float> v(nx, ny, nz);
  double a = 0.42 * nx, b = 0.38 * ny, c = 0.40 * nz;
#pragma omp parallel for schedule(static)
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        double x = (i - nx / 2.0) / a, y = (j - ny / 2.0) / b, z = (k - nz / 2.0) / c;
        v(i, j, k) = float(1.0 - (x * x + y * y + z * z));
      }
  return v;
}

// Times VTK's flying edges on the same raw volume; returns median seconds or -1.
double vtk_flying_edges(const Volume<float>& v, int threads, int runs, long long* faces) {
  const char* raw = "/tmp/vseg_bench_surface.raw";
  {
    std::ofstream f(raw, std::ios::binary);
    f.write(reinterpret_cast<const char*>(v.data.data()), std::streamsize(v.data.size() * sizeof(float)));
  }
  std::string py = std::string(R"PY(
import sys, time
import numpy as np
import vtk
from vtk.util import numpy_support
nx, ny, nz, runs, threads = )PY") + std::to_string(v.nx()) + "," + std::to_string(v.ny()) + "," +
                   std::to_string(v.nz()) + "," + std::to_string(runs) + "," + std::to_string(threads) + R"PY(
vtk.vtkSMPTools.Initialize(threads)
a = np.fromfile('/tmp/vseg_bench_surface.raw', dtype=np.float32)
img = vtk.vtkImageData()
img.SetDimensions(nx, ny, nz)
arr = numpy_support.numpy_to_vtk(a, deep=1)
img.GetPointData().SetScalars(arr)
times = []
for r in range(runs + 1):
    fe = vtk.vtkFlyingEdges3D()
    fe.SetInputData(img)
    fe.SetValue(0, 0.0)
    fe.ComputeNormalsOff(); fe.ComputeGradientsOff(); fe.ComputeScalarsOff()
    t = time.perf_counter(); fe.Update(); dt = time.perf_counter() - t
    if r: times.append(dt)
times.sort()
print(times[len(times)//2], fe.GetOutput().GetNumberOfCells(), vtk.vtkSMPTools.GetBackend(), vtk.vtkSMPTools.GetEstimatedNumberOfThreads())
)PY";
  std::string out = run_capture("/usr/bin/python3 -c \"$(cat <<'EOF'\n" + py + "\nEOF\n)\" 2>/dev/null");
  std::remove(raw);
  double t = -1;
  char backend[64] = "";
  int vtk_threads = 0;
  if (std::sscanf(out.c_str(), "%lf %lld %63s %d", &t, faces, backend, &vtk_threads) < 2) return -1;
  std::printf("  (VTK SMP backend %s, %d threads)\n", backend, vtk_threads);
  return t;
}

}  // namespace

int main(int argc, char** argv) {
  bool quick = has_arg(argc, argv, "--quick");
  int runs = quick ? 3 : 5;
  for (int i = 1; i + 1 < argc; ++i)
    if (std::string(argv[i]) == "--runs") runs = std::atoi(argv[i + 1]);
  print_csv_header();

  // --- marching cubes on 512x512x256 -------------------------------------------------
  {
    int nx = quick ? 256 : 512, ny = nx, nz = quick ? 128 : 256;
    Volume<float> v = ellipsoid(nx, ny, nz);
    std::string input = "ellipsoid_" + std::to_string(nx) + "x" + std::to_string(ny) + "x" + std::to_string(nz);
    std::printf("marching cubes, %s\n", input.c_str());
    double ours[3] = {0, 0, 0};
    std::size_t faces = 0;
    for (int threads : {1, 2}) {
      omp_set_num_threads(threads);
      Timing t = time_runs(runs, 1, [&] { faces = marching_cubes(v, 0.0f).num_faces(); });
      ours[threads] = t.median;
      std::printf("  vseg marching_cubes  %d thread(s): median %.3f s (min %.3f, max %.3f), %zu faces\n", threads,
                  t.median, t.min, t.max, faces);
      CsvRow("bench_surface", "marching_cubes", input, (long long)faces, threads).print(t.median);
    }
    for (int threads : {1, 2}) {
      long long vtk_faces = 0;
      double t = vtk_flying_edges(v, threads, runs, &vtk_faces);
      if (t < 0) {
        std::printf("  VTK vtkFlyingEdges3D: not available (python3-vtk9 for /usr/bin/python3)\n");
        break;
      }
      std::printf("  VTK vtkFlyingEdges3D %d thread(s): median %.3f s, %lld faces; ratio vseg/VTK = %.2f\n", threads, t,
                  vtk_faces, ours[threads] / t);
      CsvRow("bench_surface", "vtk_flying_edges", input, vtk_faces, threads).print(t);
    }
  }
  omp_set_num_threads(2);

  // --- Metro distance: 1M samples against a 100k-face mesh -----------------------------
  {
    int n = quick ? 160 : 256;
    Volume<float> v = ellipsoid(n, n, n);
    TriMesh fine = marching_cubes(v, 0.0f);
    TriMesh target = fine;
    DecimateParams dp;
    dp.target_faces = 100000;
    decimate_qem(target, dp);
    std::size_t samples = quick ? 200000 : 1000000;
    Points s = sample_surface(fine, samples, 1);
    Timing t = time_runs(runs, 1, [&] { (void)sample_distance(s, target); });
    std::printf("metro: %zu samples against %zu faces (BVH build included), 2 threads: median %.3f s\n", s.size(),
                target.num_faces(), t.median);
    CsvRow("bench_surface", "metro_distance", "ellipsoid_mc_vs_qem100k", (long long)s.size(), 2).print(t.median);
  }

  // --- QEM: a ~1M-face marching-cubes mesh to 20k faces ---------------------------------
  {
    int n = quick ? 200 : 410;  // ~1M faces at 410^3
    Volume<float> v = ellipsoid(n, n, n);
    TriMesh mesh = marching_cubes(v, 0.0f);
    std::size_t faces = mesh.num_faces();
    DecimateStats st;
    std::size_t out_faces = 0;
    Timing t = time_runs(std::max(3, runs - 2), 1, [&] {
      TriMesh m = mesh;
      DecimateParams dp;
      dp.target_faces = 20000;
      decimate_qem(m, dp, &st);
      out_faces = m.num_faces();
    });
    std::printf("qem decimation: %zu -> %zu faces: median %.3f s (%zu collapses)\n", faces, out_faces, t.median,
                st.collapses);
    CsvRow("bench_surface", "decimate_qem", "ellipsoid_mc_to_20k", (long long)faces, 1).print(t.median);
  }
  return 0;
}
