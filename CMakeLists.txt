cmake_minimum_required(VERSION 3.25)
project(vseg VERSION 0.1.0 LANGUAGES CXX)

# ---- build type and flags -------------------------------------------------
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(VSEG_SANITIZE "Build with -fsanitize=address,undefined" OFF)
option(VSEG_PROFILE "Build for profiling (-O2 -g -fno-omit-frame-pointer)" OFF)
option(VSEG_PREDICATE_COUNTERS "Count predicate calls and filter failures" OFF)
option(VSEG_BUILD_TESTS "Build the doctest suite" ON)
option(VSEG_BUILD_BENCH "Build benchmarks under tools/bench" ON)

# Predicates need IEEE double arithmetic without contraction: never -ffast-math.
add_compile_options(-Wall -Wextra -Wshadow -ffp-contract=off)
set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG")
if(VSEG_PROFILE)
  set(CMAKE_CXX_FLAGS_RELEASE "-O2 -g -fno-omit-frame-pointer -DNDEBUG")
endif()
if(VSEG_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address,undefined)
endif()
if(VSEG_PREDICATE_COUNTERS)
  add_compile_definitions(VSEG_PREDICATE_COUNTERS=1)
endif()

# ---- dependencies ---------------------------------------------------------
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(ZLIB REQUIRED)

# ---- modules: one static library per folder under src/ ---------------------
# vseg_module(NAME DEPS ...): every .cpp in src/NAME becomes libvseg_NAME.
function(vseg_module name)
  cmake_parse_arguments(M "" "" "DEPS" ${ARGN})
  file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/${name}/*.cpp)
  if(srcs)
    add_library(vseg_${name} STATIC ${srcs})
    target_include_directories(vseg_${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
    target_link_libraries(vseg_${name} PUBLIC ${M_DEPS})
  else()
    add_library(vseg_${name} INTERFACE)
    target_include_directories(vseg_${name} INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/src)
    target_link_libraries(vseg_${name} INTERFACE ${M_DEPS})
  endif()
endfunction()

vseg_module(core     DEPS OpenMP::OpenMP_CXX)
vseg_module(volume   DEPS vseg_core)
vseg_module(delaunay DEPS vseg_core)
vseg_module(surface  DEPS vseg_core vseg_delaunay)
vseg_module(cluster  DEPS vseg_core Eigen3::Eigen)
vseg_module(io       DEPS vseg_core vseg_volume vseg_surface ZLIB::ZLIB)
vseg_module(vseg     DEPS vseg_core vseg_volume vseg_delaunay vseg_surface vseg_cluster vseg_io)

add_library(vseg_all INTERFACE)
target_link_libraries(vseg_all INTERFACE vseg_vseg)

# ---- the CLI: every tools/vseg/*.cpp registers its own subcommands ----------
file(GLOB vseg_cli_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tools/vseg/*.cpp)
add_executable(vseg ${vseg_cli_srcs})
target_link_libraries(vseg PRIVATE vseg_all)
target_compile_definitions(vseg PRIVATE VSEG_VERSION="${PROJECT_VERSION}")
set_target_properties(vseg PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

# ---- benchmarks: tools/bench/bench_*.cpp, each its own program ---------------
if(VSEG_BUILD_BENCH)
  file(GLOB bench_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tools/bench/bench_*.cpp)
  foreach(src ${bench_srcs})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_link_libraries(${name} PRIVATE vseg_all)
    set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
  endforeach()
endif()

# ---- tests: tests/test_*.cpp, one doctest program each, sharing one main ----
if(VSEG_BUILD_TESTS)
  enable_testing()
  find_package(doctest REQUIRED)
  add_library(vseg_doctest_main OBJECT tests/doctest_main.cpp)
  target_link_libraries(vseg_doctest_main PUBLIC doctest::doctest)
  file(GLOB test_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_*.cpp)
  foreach(src ${test_srcs})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src} $<TARGET_OBJECTS:vseg_doctest_main>)
    target_link_libraries(${name} PRIVATE vseg_all doctest::doctest)
    target_compile_definitions(${name} PRIVATE
      VSEG_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}"
      VSEG_CLI="$<TARGET_FILE:vseg>")
    add_dependencies(${name} vseg)
    set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
    add_test(NAME ${name} COMMAND ${name} WORKING_DIRECTORY ${CMAKE_BINARY_DIR})
    set_tests_properties(${name} PROPERTIES TIMEOUT 600 ENVIRONMENT "OMP_NUM_THREADS=2")
  endforeach()
endif()
