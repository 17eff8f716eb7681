// vseg convert IN OUT [--type T] [--compress] [--ascii]: volume or mesh format conversion by
// extension. Meshes: --ascii for STL/PLY/VTU text, --compress for zlib'd VTU arrays.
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
  throw Error("convert: unknown --type '" + type + "' (uint8 int16 uint16 int32 float32 float64)");
}

int run_convert(cli::Args& a) {
  std::string in = a.positional("IN");
  std::string out = a.positional("OUT");
  auto type = a.take("--type");
  bool compress = a.take_flag("--compress");
  bool ascii = a.take_flag("--ascii");
  auto msh = a.take("--msh-version");
  a.finish();
  if (cli::is_mesh_path(in) && !is_volume_path(in)) {
    if (!cli::is_mesh_path(out)) fail(out, "unsupported mesh output format '" + file_extension(out) + "'");
    MeshWriteOptions mo;
    mo.binary = !ascii;
    mo.compress = compress;
    if (msh) mo.msh_version = *msh == "2.2" || *msh == "22" ? 22 : 41;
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
    throw Error("convert: --compress applies to .mha/.mhd (use a .gz extension for NIfTI and INRIMAGE)");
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

cli::Registrar reg_convert{{"convert", "IN OUT [--type uint8|int16|uint16|int32|float32|float64] [--compress] [--ascii] [--msh-version 4.1|2.2]",
                            "convert a volume or a mesh between formats (by extension); volumes may change voxel type",
                            run_convert}};

}  // namespace
}  // namespace vseg
