// libFuzzer harness: Json::parse, Json::dump and MeshParams::from_json (vseg mesh --config) on text in memory.
#include "fuzz_common.hpp"
#include "io/json.hpp"
#include "mesh/params.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  // In memory: the JSON parser (sidecars, --config files), then the mesher's config reader.
  vseg::fuzz::guarded([&] {
    vseg::Json j = vseg::Json::parse(std::string(vseg::fuzz::as_text(data, size)), "config.json");
    j.dump(2);  // the writer must take whatever the parser built
    vseg::MeshParams::from_json(j, "config.json").validate("config.json");
  });
  return 0;
}
