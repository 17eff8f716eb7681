// libFuzzer harness: list_tar on bytes held in memory; every member it lists must lie inside the buffer.
#include "fuzz_common.hpp"
#include "io/tar.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  // In memory: the archive lister the .inv3 reader uses.
  vseg::fuzz::guarded([&] {
    if (!vseg::is_tar(data, size)) return;
    for (const vseg::TarMember& m : vseg::list_tar(data, size, "in.tar"))
      if (m.offset > size || m.size > size - m.offset) std::abort();  // a member outside the buffer
  });
  return 0;
}
