// libFuzzer harness: parse_dimacs_max + load_dimacs on DIMACS max-flow text in memory.
#include "fuzz_common.hpp"
#include <vector>

#include "cluster/dimacs.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  // In memory: the parser, then the loader into a max-flow graph (s/t arcs, duplicates).
  vseg::fuzz::guarded([&] {
    vseg::cluster::DimacsGraph gr = vseg::cluster::parse_dimacs_max(vseg::fuzz::as_text(data, size), "in.max");
    vseg::cluster::MaxFlow<double> g;
    std::vector<std::uint32_t> node_of;
    vseg::cluster::load_dimacs(gr, g, node_of);
  });
  return 0;
}
