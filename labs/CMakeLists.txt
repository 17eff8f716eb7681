# Course labs (labs/README.md), built with -DVSEG_LABS=ON. Every folder labs/NN-name/ is one
# lab: lab.hpp (the functions to write), student/*.cpp (the skeleton), solution/*.cpp (the
# reference answer), test_lab.cpp (doctest, one TEST_CASE per step, named "stepN: ..."),
# bench_lab.cpp (the performance part) and lab.cmake (set(lab_libs ...): the vseg libraries
# it links; only those are built for it). Targets per lab NN:
#   labNN_test_student, labNN_test_solution    the steps against either set of files
#   labNN_bench_student, labNN_bench_solution  the performance part
# The test and benchmark sources are compiled once (object libraries) and linked twice.
# labs/run NN [--solution] builds and runs one lab; the target `labs` builds them all.
find_package(doctest REQUIRED)
add_library(vseg_lab_main OBJECT ${PROJECT_SOURCE_DIR}/tests/doctest_main.cpp)
target_link_libraries(vseg_lab_main PUBLIC doctest::doctest)
add_custom_target(labs)

file(GLOB lab_dirs LIST_DIRECTORIES true CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/[0-9][0-9]-*)
foreach(dir ${lab_dirs})
  if(NOT IS_DIRECTORY ${dir} OR NOT EXISTS ${dir}/lab.cmake)
    continue()
  endif()
  get_filename_component(name ${dir} NAME)
  string(SUBSTRING ${name} 0 2 nn)
  set(lab_libs "")
  include(${dir}/lab.cmake)
  set(libs ${lab_libs} OpenMP::OpenMP_CXX)

  add_library(lab${nn}_test_obj OBJECT ${dir}/test_lab.cpp)
  target_link_libraries(lab${nn}_test_obj PUBLIC ${libs} doctest::doctest)
  target_include_directories(lab${nn}_test_obj PUBLIC ${dir} ${CMAKE_CURRENT_SOURCE_DIR})
  add_library(lab${nn}_bench_obj OBJECT ${dir}/bench_lab.cpp)
  target_link_libraries(lab${nn}_bench_obj PUBLIC ${libs})
  target_include_directories(lab${nn}_bench_obj PUBLIC ${dir} ${CMAKE_CURRENT_SOURCE_DIR})

  foreach(who student solution)
    file(GLOB impl CONFIGURE_DEPENDS ${dir}/${who}/*.cpp)
    add_library(lab${nn}_${who} OBJECT ${impl})
    target_link_libraries(lab${nn}_${who} PUBLIC ${libs})
    target_include_directories(lab${nn}_${who} PUBLIC ${dir} ${CMAKE_CURRENT_SOURCE_DIR})
    add_executable(lab${nn}_test_${who} $<TARGET_OBJECTS:lab${nn}_test_obj>
                   $<TARGET_OBJECTS:lab${nn}_${who}> $<TARGET_OBJECTS:vseg_lab_main>)
    target_link_libraries(lab${nn}_test_${who} PRIVATE ${libs} doctest::doctest)
    add_executable(lab${nn}_bench_${who} $<TARGET_OBJECTS:lab${nn}_bench_obj> $<TARGET_OBJECTS:lab${nn}_${who}>)
    target_link_libraries(lab${nn}_bench_${who} PRIVATE ${libs})
    set_target_properties(lab${nn}_test_${who} lab${nn}_bench_${who} PROPERTIES
                          RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/labs)
    add_dependencies(labs lab${nn}_test_${who} lab${nn}_bench_${who})
  endforeach()
endforeach()
