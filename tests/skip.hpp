// Tests that need something the machine may lack (a peer program, a sample data file from
// tools/get_sample_data) are skipped with doctest's skip decorator, so the summary counts
// them ("N skipped") and the reason is printed once, when the test program starts:
//
//   TEST_CASE("real data: ..." * doctest::skip(vseg::testing::skip_unless(
//                 !vseg::testing::sample_data("Cranium.inv3").empty(), "data/Cranium.inv3 (tools/get_sample_data)")))
#pragma once
#include <cstdio>
#include <filesystem>
#include <string>

namespace vseg::testing {

// True (skip) when `available` is false; says what is missing on stderr.
inline bool skip_unless(bool available, const std::string& needs) {
  if (!available) std::fprintf(stderr, "[skip] a test case needs %s, which is missing here\n", needs.c_str());
  return !available;
}

// A file or directory fetched by tools/get_sample_data: VSEG_SOURCE_DIR/data/NAME, then
// /work/data/NAME; empty when neither exists.
inline std::string sample_data(const std::string& name) {
  for (std::filesystem::path d : {std::filesystem::path(VSEG_SOURCE_DIR) / "data", std::filesystem::path("/work/data")})
    if (std::filesystem::exists(d / name)) return (d / name).string();
  return {};
}

}  // namespace vseg::testing
