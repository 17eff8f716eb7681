// Options shared by the image-stage subcommands (edges, sizing, corners, filter, slice).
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

namespace vseg::cli {

// Reads any volume as float (with its geometry).
inline Volume<float> read_float_volume(const std::string& path) { return convert_volume<float>(read_volume(path)); }

// "--tissue bone,soft" and/or repeated "--window lo:hi:gamma" (gamma optional), with
// "--sigma MM --low T --high T" overriding the Canny parameters of every window.
// Without any: --tissue bone,soft for CT-like data. Returns the window list.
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
    if (v.size() != 2 && v.size() != 3) throw Error(a.command() + ": --window expects lo:hi[:gamma], got '" + *s + "'");
    TissueWindow tw;
    tw.name = "window " + *s;
    tw.window = {v[0], v[1], v.size() == 3 ? v[2] : 1.0};
    w.push_back(tw);
  }
  if (w.empty()) w = tissue_presets("bone,soft");
  const double sigma = a.take_double("--sigma", -1), low = a.take_double("--low", -1), high = a.take_double("--high", -1);
  for (TissueWindow& t : w) {
    if (sigma >= 0) t.canny.sigma_mm = sigma;
    if (low >= 0) t.canny.low = low;
    if (high >= 0) t.canny.high = high;
  }
  return w;
}

// Path of the .xyz file written beside a volume: "out/edges.nii.gz" -> "out/edges.xyz".
inline std::string beside(const std::string& path, const std::string& new_ext) {
  const std::string ext = file_extension(path);
  return path.substr(0, path.size() - ext.size()) + new_ext;
}

}  // namespace vseg::cli
