// libFuzzer harness: the reader of `vseg gmm SAMPLES.txt` (rows of numbers, '#' comments).
//
// The reader is a function private to tools/vseg/cmd_gmm.cpp (read_rows, in an anonymous
// namespace). Including that file here makes it part of this translation unit, so the
// harness calls the very code the command runs instead of a copy; CMake links the CLI's
// option machinery (tools/vseg/cli.cpp) for the command's static registration.
#include "fuzz_common.hpp"
#include "../../tools/vseg/cmd_gmm.cpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = vseg::fuzz::put_file("samples.txt", data, size);
  vseg::fuzz::guarded([&] {
    int cols = 0;
    std::vector<double> rows = vseg::read_rows(path, cols);
    // What run_gmm does next with them: n samples of `cols` features, validated.
    vseg::cluster::SampleView s{rows.data(), nullptr, rows.size() / std::size_t(cols), cols};
    vseg::cluster::validate_samples(s, "samples.txt");
  });
  return 0;
}
