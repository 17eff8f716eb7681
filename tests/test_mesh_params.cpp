// Tests of src/mesh/params: the thesis's defaults, the JSON round trip, and errors that name
// the parameter.
#include <doctest/doctest.h>

#include <set>
#include <string>

#include "core/error.hpp"
#include "mesh/params.hpp"

using namespace vseg;

TEST_CASE("MeshParams: the thesis's defaults, and one table row per member") {
  const MeshParams p;
  CHECK(p.alpha == 10);  // §5.2: split only when the angle exceeds 10 degrees
  CHECK(p.T == 0.1);     // eq. 4.2's example threshold
  CHECK(p.K == 0.8);
  CHECK(p.L_min == 1.5);
  CHECK(p.alpha_min == 1);  // only the near-flat new tets (mesh/adapt.hpp)
  CHECK(p.max_vertices == 0);  // the sizing field decides
  std::set<std::string> keys;
  for (const MeshParamField& f : mesh_param_fields()) {
    CAPTURE(f.key);
    CHECK(keys.insert(f.key).second);
    CHECK(std::string(f.meaning).size() > 10);
    CHECK(f.lo <= f.get(p));  // every default is in its own range
    CHECK(f.get(p) <= f.hi);
  }
  CHECK(p.to_json().size() == keys.size());
  CHECK_NOTHROW(p.validate());
}

TEST_CASE("MeshParams: to_json -> from_json is the identity, and a partial object keeps the defaults") {
  MeshParams p;
  p.K = 0.25;
  p.T_avg = 70;
  p.L_min = 0.75;
  p.alpha = 12.5;
  p.iterations = 3;
  p.max_vertices = 52000;
  p.alpha_min = 7.5;
  p.tolerance = 0.05;
  const MeshParams q = MeshParams::from_json(Json::parse(p.to_json().dump(2)));
  CHECK(q.to_json() == p.to_json());
  CHECK(q.max_vertices == 52000);
  CHECK(q.iterations == 3);
  CHECK(q.alpha_min == 7.5);
  const MeshParams r = MeshParams::from_json(Json::parse(R"({"T_avg": 30, "alpha": 20})"));
  CHECK(r.T_avg == 30);
  CHECK(r.alpha == 20);
  CHECK(r.K == MeshParams{}.K);
  CHECK(r.L_min == MeshParams{}.L_min);
}

TEST_CASE("MeshParams: unknown keys, wrong types, fractions of counts and out-of-range values are errors") {
  auto message = [](const char* text) {
    try {
      MeshParams::from_json(Json::parse(text), "cfg.json");
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  CHECK(message(R"({"Lmin": 1})") == "cfg.json: unknown mesh parameter 'Lmin'");
  CHECK(message(R"({"K": "0.8"})") == "cfg.json: K must be a number");
  CHECK(message(R"({"iterations": 2.5})") == "cfg.json: iterations must be an integer");
  CHECK(message(R"({"alpha": 95})").find("cfg.json: alpha = 95 is outside") == 0);
  CHECK(message(R"({"alpha_min": 75})").find("cfg.json: alpha_min = 75 is outside") == 0);  // > the regular tet's 70.5
  CHECK(message(R"({"alpha_min": -1})").find("cfg.json: alpha_min") == 0);
  CHECK(message(R"({"L_min": 0})").find("cfg.json: L_min") == 0);
  CHECK(message(R"([1, 2])") == "cfg.json: expected a JSON object of mesh parameters");
  MeshParams bad;
  bad.T = 2;
  CHECK_THROWS_AS(bad.validate(), Error);
}
