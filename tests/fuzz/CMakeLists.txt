# libFuzzer harnesses, one program per reader: tests/fuzz/fuzz_<reader>.cpp -> fuzz_<reader>
# (in <build>/fuzz). Only configured with -DVSEG_FUZZ=ON, which also instruments the
# libraries (top-level CMakeLists.txt). `fuzz_all` builds them all; tools/fuzz.sh runs them.
file(GLOB fuzz_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.cpp)
set(fuzz_targets "")
foreach(src ${fuzz_srcs})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE vseg_io)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
  list(APPEND fuzz_targets ${name})
endforeach()
# Readers outside io: DIMACS and the gmm samples (cluster), the mesher's --config (mesh).
target_link_libraries(fuzz_dimacs PRIVATE vseg_cluster)
target_link_libraries(fuzz_gmm_samples PRIVATE vseg_cluster)
target_link_libraries(fuzz_json_config PRIVATE vseg_mesh)
# The gmm samples reader is private to the command's source file, which the harness
# includes; the command's static registration needs the CLI's option machinery.
target_sources(fuzz_gmm_samples PRIVATE ${PROJECT_SOURCE_DIR}/tools/vseg/cli.cpp)
target_include_directories(fuzz_gmm_samples PRIVATE ${PROJECT_SOURCE_DIR}/tools/vseg)
add_custom_target(fuzz_all DEPENDS ${fuzz_targets})
# The seed generator (a plain program, instrumented like the rest but without libFuzzer's
# main): make_fuzz_corpus OUTDIR writes OUTDIR/<reader>/seed_*; tools/fuzz.sh calls it.
add_executable(make_fuzz_corpus make_corpus.cpp)
target_link_libraries(make_fuzz_corpus PRIVATE vseg_io vseg_mesh)
set_target_properties(make_fuzz_corpus PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
