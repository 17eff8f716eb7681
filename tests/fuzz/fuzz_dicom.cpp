// libFuzzer harness: parse_dicom_image + decode_dicom_frame on one DICOM file in memory.
#include "fuzz_common.hpp"
#include <vector>

#include "io/dicom_parse.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  // In memory: the header parser, then the frame decoder on what it accepted.
  vseg::fuzz::guarded([&] {
    vseg::DicomImageHeader h;
    if (!vseg::parse_dicom_image(data, size, "in.dcm", h)) return;
    std::vector<std::int64_t> frame(std::size_t(h.rows) * std::size_t(h.columns));
    vseg::decode_dicom_frame(h, data, frame.data());
  });
  return 0;
}
