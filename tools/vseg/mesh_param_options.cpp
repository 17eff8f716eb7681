#include "mesh_param_options.hpp"

#include <algorithm>
#include <cctype>

#include "core/error.hpp"
#include "io/json.hpp"

namespace vseg::cli {

namespace {
bool wanted(const std::vector<std::string>& keys, const char* key) {
  return keys.empty() || std::find(keys.begin(), keys.end(), key) != keys.end();
}
}  // namespace

std::string mesh_option_name(const std::string& key) {
  if (key == "K" || key == "T_avg" || key == "L_min" || key == "alpha" || key == "alpha_min") return "--" + key;
  if (key == "T") return "--split-threshold";
  std::string s = "--" + key;
  for (char& c : s)
    if (c == '_') c = '-';
  return s;
}

void take_mesh_params(Args& a, MeshParams& mp, const std::vector<std::string>& keys) {
  for (const MeshParamField& f : mesh_param_fields()) {
    if (!wanted(keys, f.key)) continue;
    const std::string name = mesh_option_name(f.key);
    if (auto v = a.take(name)) {
      // Checked as a JSON value would be (range, integral counts), then set.
      Json value;
      try {
        value = Json::parse(*v, name);
      } catch (const Error&) {
        throw Error(name + ": '" + *v + "' is not a number");
      }
      Json j = Json::object();
      j.set(f.key, value);
      f.set(mp, f.get(MeshParams::from_json(j, name)));
    }
  }
}

std::vector<Option> mesh_param_options(const MeshParams& mp, const std::vector<std::string>& keys) {
  std::vector<Option> o;
  for (const MeshParamField& f : mesh_param_fields()) {
    if (!wanted(keys, f.key)) continue;
    std::string arg = f.unit[0] ? f.unit : (f.integer ? "N" : "X");
    for (char& c : arg) c = char(std::toupper(static_cast<unsigned char>(c)));
    const double v = f.get(mp);
    o.push_back(described(mesh_option_name(f.key), arg, f.integer ? num((long long)v) : num(v), f.meaning));
  }
  return o;
}

}  // namespace vseg::cli
