// Options and helpers shared by the image-stage subcommands (edges, sizing, corners, filter, slice).
#pragma once
#include <string>
#include <vector>

#include "cli.hpp"
#include "core/error.hpp"
#include "core/file_util.hpp"
#include "io/volume_io.hpp"
#include "volume/canny3d.hpp"
#include "volume/diffusion.hpp"
#include "volume/tissue_edges.hpp"
#include "vseg/stages.hpp"

namespace vseg::cli {

// Reads any volume as float (with its geometry).
inline Volume<float> read_float_volume(const std::string& path) { return convert_volume<float>(read_volume(path)); }

// vseg run / vseg mesh: the switch of PipelineParams::edge_midlevel.
inline constexpr const char* kDetectorPositionsHelp =
    "edge points stay at the detector's gradient maxima (default: moved along their normal onto their intensity "
    "ramp's interface, the step of equal area between two plateaus or the mid-level crossing where the ramp turns "
    "back; src/volume/edge_level.hpp)";
// vseg run / vseg mesh: the switch of PipelineParams::edge_smoothing.
inline constexpr const char* kEdgeSmoothingHelp =
    "move each edge point along its normal onto the least-squares quadric of the edge points within 3 voxels whose "
    "normals agree with its own (smoother surfaces on clean curved data, not on the scans: "
    "src/volume/edge_smoothing.hpp has the measurements)";

// vseg run / vseg mesh: the switch of PipelineParams::corner_refine.
inline constexpr const char* kCornerRefineHelp =
    "move each SUSAN corner on a smooth patch of edge surface onto the plane fitted to its edge points (clean "
    "curved data: the solids' spurious corners onto the surface; not on the scans: src/volume/corner_refine.hpp has "
    "the measurements)";

// vseg run / vseg mesh: the switch of PipelineParams::creases.
inline constexpr const char* kCreasesHelp =
    "find points on the creases of the edge surface (where two faces meet at an angle) and keep mesh vertices on "
    "them (solids: mean surface error down, box 0.095 -> 0.027 mm at 5k faces; not on the scans, whose mesh quality "
    "drops: src/volume/creases.hpp has the measurements)";

// The edge-detection options of edges, sizing (and their table rows): "--tissue bone,soft"
// and/or repeated "--window lo:hi:gamma" (gamma optional), with "--sigma MM --low T --high T"
// overriding the Canny parameters of every window. Without any: --tissue bone,soft.
inline std::vector<Option> edge_options() {
  const CannyParams soft = tissue_preset("soft").canny, bone = tissue_preset("bone").canny, plain{};
  auto per_window = [&](double s, double b, double w) {
    return "per window: soft " + num(s) + ", bone " + num(b) + ", --window " + num(w);
  };
  return {
      described("--tissue", "LIST", "bone,soft unless --window is given",
                "tissue presets (soft, bone), comma-separated; each is an intensity window + Canny, §5.1"),
      described("--window", "LO:HI[:GAMMA]", "none",
                "intensity window mapped to [0,1] by a power law with exponent GAMMA (1 if left out), §5.1")
          .repeated(),
      described("--sigma", "MM", per_window(soft.sigma_mm, bone.sigma_mm, plain.sigma_mm),
                "Gaussian smoothing before the gradient (Canny), mm"),
      described("--low", "T", per_window(soft.low, bone.low, plain.low),
                "hysteresis low threshold on |grad| of the windowed image, per mm"),
      described("--high", "T", per_window(soft.high, bone.high, plain.high),
                "hysteresis high threshold on |grad| of the windowed image, per mm"),
  };
}

inline std::vector<TissueWindow> take_edge_options(Args& a) {
  std::vector<TissueWindow> w;
  if (auto t = a.take("--tissue")) w = tissue_presets(*t);
  while (auto s = a.take("--window")) {
    std::vector<double> v;
    std::string cur;
    for (char c : *s + ":") {
      if (c == ':') {
        v.push_back(parse_numbers(cur, "--window")[0]);
        cur.clear();
      } else {
        cur += c;
      }
    }
    if (v.size() != 2 && v.size() != 3) throw Error("--window expects lo:hi[:gamma], got '" + *s + "'");
    TissueWindow tw;
    tw.name = "window " + *s;
    tw.window = {v[0], v[1], v.size() == 3 ? v[2] : 1.0};
    w.push_back(tw);
  }
  if (w.empty()) w = tissue_presets("bone,soft");
  const auto sigma = a.take("--sigma"), low = a.take("--low"), high = a.take("--high");
  auto number = [](const std::string& name, const std::string& v) {
    std::vector<double> d = parse_numbers(v, name);
    if (d.size() != 1 || !(d[0] >= 0)) throw Error(name + " expects a number >= 0, got '" + v + "'");
    return d[0];
  };
  for (TissueWindow& t : w) {
    if (sigma) t.canny.sigma_mm = number("--sigma", *sigma);
    if (low) t.canny.low = number("--low", *low);
    if (high) t.canny.high = number("--high", *high);
  }
  return w;
}

// vseg run / vseg mesh: --intensity-scale S|auto (PipelineParams::intensity_scale).
inline Option intensity_scale_option() {
  return described("--intensity-scale", "S", "auto",
                   "multiply the intensity parameters stated in HU (diffusion kappa, SUSAN t, merging rho) by S; "
                   "auto: 1 with the CT tissue presets, the first --window's width / 1000 with --window");
}
inline double take_intensity_scale(Args& a, const std::vector<TissueWindow>& windows) {
  const std::string s = a.take_or("--intensity-scale", "auto");
  if (s == "auto") return auto_intensity_scale(windows);
  const std::vector<double> d = parse_numbers(s, "--intensity-scale");
  if (d.size() != 1 || !(d[0] > 0)) throw Error("--intensity-scale expects 'auto' or a number > 0, got '" + s + "'");
  return d[0];
}

// Path of the .xyz file written beside a volume: "out/edges.nii.gz" -> "out/edges.xyz".
inline std::string beside(const std::string& path, const std::string& new_ext) {
  const std::string ext = file_extension(path);
  return path.substr(0, path.size() - ext.size()) + new_ext;
}

}  // namespace vseg::cli
