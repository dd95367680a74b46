find_package(GTest REQUIRED)
include(GoogleTest)

# flotilla_test(<name> SOURCES ... LIBS ...): one GoogleTest binary, discovered by ctest.
function(flotilla_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main)
  flotilla_warnings(${name})
  target_compile_definitions(${name} PRIVATE FLOTILLA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

flotilla_test(synth_tests
  SOURCES
    synth/algorithms_test.cc
    synth/counts_test.cc
    synth/general_n_test.cc
    synth/invariants_test.cc
    synth/label_test.cc
    synth/rule_matching_test.cc
    synth/shape_id_test.cc
    synth/verify_test.cc
  LIBS flotilla_synth)

flotilla_test(idl_tests
  SOURCES idl/proto_roundtrip_test.cc idl/dds_roundtrip_test.cc
  LIBS flotilla_proto flotilla_idl CycloneDDS::ddsc)

flotilla_test(deploy_tests
  SOURCES deploy/target_io_test.cc deploy/ruleset_io_test.cc deploy/cli_test.cc deploy/sim_cli_test.cc
  LIBS flotilla_deploy)
target_compile_definitions(deploy_tests PRIVATE FLOTILLA_BIN="$<TARGET_FILE:flotilla>")
add_dependencies(deploy_tests flotilla)

if(FLOTILLA_BUILD_BENCH)
  add_subdirectory(bench)
endif()

flotilla_test(world_tests
  SOURCES world/microscopic_test.cc world/agent_world_test.cc
  LIBS flotilla_world)

flotilla_test(agent_tests
  SOURCES agent/link_model_test.cc agent/controller_test.cc
  LIBS flotilla_agent)
