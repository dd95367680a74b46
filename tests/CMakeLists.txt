find_package(GTest REQUIRED)
include(GoogleTest)

# flotilla_test(<name> SOURCES ... LIBS ...): one GoogleTest binary, discovered by ctest.
function(flotilla_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main)
  flotilla_warnings(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES ENVIRONMENT "FLOTILLA_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endfunction()

flotilla_test(synth_tests
  SOURCES
    synth/algorithms_test.cc
    synth/counts_test.cc
    synth/invariants_test.cc
    synth/label_test.cc
    synth/rule_matching_test.cc
    synth/shape_id_test.cc
  LIBS flotilla_synth)
