// The mesher's parameters on the command line (vseg mesh, vseg run): one option per row of
// MeshParams' table (mesh/params.hpp), its name, help line and range check taken from there,
// so that both commands spell, document and refuse a value the same way.
#pragma once
#include <string>
#include <vector>

#include "cli.hpp"
#include "mesh/params.hpp"

namespace vseg::cli {

// The command-line name of a MeshParams key: the thesis's symbols keep their spelling
// (--K, --T_avg, --L_min, --alpha, --alpha_min), the others are kebab-case
// (--max-vertices); eq. 4.2's one-letter T is --split-threshold.
std::string mesh_option_name(const std::string& key);

// Sets the members of `mp` whose options are given, for the keys in `keys` (empty: every
// key). Each value is checked as report.json's mesh_parameters would be (a number, an
// integer where the table says so, inside the table's range); a bad one throws
// Error("--K: K = -1 is outside its range").
void take_mesh_params(Args& a, MeshParams& mp, const std::vector<std::string>& keys = {});

// The help rows of those options, defaults from `mp`.
std::vector<Option> mesh_param_options(const MeshParams& mp, const std::vector<std::string>& keys = {});

}  // namespace vseg::cli
