// vseg convert IN OUT (or IN -o OUT) [--type T] [--compress] [--ascii] [--msh-version V]:
// volume or mesh format conversion by extension. Meshes: --ascii for STL/PLY/VTU text,
// --compress for zlib'd VTU arrays, --msh-version for Gmsh files.
//
// The geometry (dims, spacing, origin, direction) is carried over exactly. --type converts
// the voxel values (uint8 int16 uint16 int32 float32 float64): narrowing rounds to nearest
// and saturates, and the number of saturated voxels is reported. --compress selects
// MetaImage CompressedData (zlib) for .mha/.mhd; gzip for NIfTI and INRIMAGE is chosen by
// the .gz extension. The output is written atomically: on any error no OUT file remains.
#include <cstdio>
#include <limits>
#include <string>

#include "cli.hpp"
#include "cli_mesh.hpp"
#include "io/mesh_io.hpp"
#include "core/error.hpp"
#include "core/file_util.hpp"
#include "io/metaimage.hpp"
#include "io/volume_io.hpp"

namespace vseg {
namespace {

template <class U>
AnyVolume to_type(const AnyVolume& in, std::size_t& saturated) {
  saturated = 0;
  std::visit(
      [&](const auto& v) {
        using T = typename std::decay_t<decltype(v)>::value_type;
        if constexpr (std::is_integral_v<U>) {
          for (T x : v.data) {
            double d = double(x);
            if (!(d >= double(std::numeric_limits<U>::lowest()) - 0.5) || d > double(std::numeric_limits<U>::max()) + 0.5)
              ++saturated;
          }
        }
      },
      in);
  return convert_volume<U>(in);
}

AnyVolume convert_to(const AnyVolume& in, const std::string& type, std::size_t& saturated) {
  if (type == "uint8") return to_type<std::uint8_t>(in, saturated);
  if (type == "int16") return to_type<std::int16_t>(in, saturated);
  if (type == "uint16") return to_type<std::uint16_t>(in, saturated);
  if (type == "int32") return to_type<std::int32_t>(in, saturated);
  if (type == "float32" || type == "float") return to_type<float>(in, saturated);
  if (type == "float64" || type == "double") return to_type<double>(in, saturated);
  throw Error("unknown --type '" + type + "' (uint8 int16 uint16 int32 float32 float64)");
}

int run_convert(cli::Args& a) {
  std::string in = a.positional("IN");
  const auto out_arg = a.positional_opt();
  const auto out_opt = a.take("--output");
  if (out_arg && out_opt) throw Error("give OUT either as an argument or with -o, not both");
  if (!out_arg && !out_opt) throw Error("missing argument OUT (see vseg convert --help)");
  const std::string out = out_arg ? *out_arg : *out_opt;
  auto type = a.take("--type");
  bool compress = a.take_flag("--compress");
  bool ascii = a.take_flag("--ascii");
  const std::string msh = a.take_string("--msh-version");
  a.finish();
  if (msh != "4.1" && msh != "41" && msh != "2.2" && msh != "22")
    throw Error("--msh-version must be 4.1 or 2.2, got '" + msh + "'");
  if (cli::is_mesh_path(in) && !is_volume_path(in)) {
    if (!cli::is_mesh_path(out)) fail(out, "unsupported mesh output format '" + file_extension(out) + "'");
    MeshWriteOptions mo;
    mo.binary = !ascii;
    mo.compress = compress;
    mo.msh_version = msh == "2.2" || msh == "22" ? 22 : 41;
    cli::AnyMesh m = cli::read_any_mesh(in);
    if (m.has_tets) {
      if (!is_tet_mesh_path(out)) fail(out, "cannot hold tetrahedra (use .vtu .vtk .msh .mesh .node)");
      write_tet_mesh(out, m.tets, mo);
      std::printf("wrote %s (%zu points, %zu tets)\n", out.c_str(), m.tets.num_points(), m.tets.num_tets());
    } else {
      write_tri_mesh(out, m.tris, mo);
      std::printf("wrote %s (%zu points, %zu triangles)\n", out.c_str(), m.tris.num_points(), m.tris.num_faces());
    }
    return 0;
  }
  // Check everything about the output before reading, so a bad request costs nothing.
  const std::string oext = file_extension(out);
  const bool meta = oext == ".mha" || oext == ".mhd";
  if (compress && !meta)
    throw Error("--compress applies to .mha/.mhd (use a .gz extension for NIfTI and INRIMAGE)");
  if (!is_volume_path(out) || oext == ".nrrd" || oext == ".nhdr")
    fail(out, "unsupported output format '" + oext + "' (write: .nii .nii.gz .mha .mhd .inr .inr.gz .raw)");
  if (type) {
    std::size_t dummy;
    convert_to(AnyVolume(Volume<std::uint8_t>()), *type, dummy);  // validates the name
  }
  AnyVolume vol = read_volume(in);
  if (type) {
    std::size_t saturated = 0;
    vol = convert_to(vol, *type, saturated);
    if (saturated)
      std::fprintf(stderr, "vseg convert: %zu voxels saturated converting to %s\n", saturated, type->c_str());
  }
  if (meta) {
    MetaImageWriteOptions opt;
    opt.compress = compress;
    write_metaimage(out, vol, opt);
  } else {
    write_volume(out, vol);
  }
  const Grid& g = grid_of(vol);
  std::printf("wrote %s (%lld x %lld x %lld, %s)\n", out.c_str(), (long long)g.dims[0], (long long)g.dims[1],
              (long long)g.dims[2], dtype_name(dtype_of(vol)));
  return 0;
}

cli::Registrar reg_convert{{
    .name = "convert",
    .stage = cli::Stage::data,
    .rank = 2,
    .usage = "IN OUT",
    .summary = "convert a volume or a mesh between formats (by extension); volumes may change voxel type",
    .options =
        {
            cli::described("-o, --output", "FILE", "the OUT argument", "output file, instead of the OUT argument"),
            cli::described("--type", "TYPE", "the input's type",
                           "volumes: voxel type uint8 int16 uint16 int32 float32 float64 (rounds, saturates)"),
            cli::flag("--compress", "zlib-compressed data: .mha/.mhd volumes, .vtu meshes"),
            cli::flag("--ascii", "meshes: text STL/PLY/VTU instead of binary"),
            cli::option("--msh-version", "4.1|2.2", "4.1", "meshes: Gmsh .msh file format version"),
        },
    .run = run_convert,
}};

}  // namespace
}  // namespace vseg
