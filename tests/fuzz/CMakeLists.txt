# One fuzz target per input surface (README "Security and reliability").
#
# Each target is a LLVMFuzzerTestOneInput. Under FLOTILLA_FUZZ (the asan
# preset: clang, libFuzzer) it is a fuzzer, and ctest runs each for FLOTILLA_FUZZ_SECONDS
# from its seed corpus; in the other builds it is linked with replay_main.cc
# and ctest runs it over its seed corpus and the inputs that once crashed it
# (regressions/<name>/), so that every crash found stays fixed in every build.
set(FLOTILLA_FUZZ_SECONDS 8 CACHE STRING "Seconds each fuzz target runs under ctest under FLOTILLA_FUZZ")
set(FUZZ_DIR ${CMAKE_CURRENT_SOURCE_DIR})
add_custom_target(fuzz_targets)

# flotilla_fuzz(<name> LIBS ... SEEDS <dir>...): tests/fuzz/<name>_fuzz.cc.
function(flotilla_fuzz name)
  cmake_parse_arguments(F "" "" "LIBS;SEEDS" ${ARGN})
  set(exe ${name}_fuzz)
  add_executable(${exe} ${name}_fuzz.cc fuzz_files.cc)
  # The replay main asks whether the target defines LLVMFuzzerInitialize (a
  # weak symbol): only a unit of its own can ask.
  set_target_properties(${exe} PROPERTIES UNITY_BUILD OFF)
  target_include_directories(${exe} PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(${exe} PRIVATE ${F_LIBS})
  flotilla_warnings(${exe})
  target_compile_definitions(${exe} PRIVATE FLOTILLA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(fuzz_targets ${exe})
  # (A target whose seeds are all shipped files has no corpus folder of its
  # own: git keeps no empty folder.)
  set(seeds)
  if(EXISTS ${FUZZ_DIR}/corpus/${name})
    list(APPEND seeds ${FUZZ_DIR}/corpus/${name})
  endif()
  foreach(d IN LISTS F_SEEDS)
    list(APPEND seeds ${PROJECT_SOURCE_DIR}/${d})
  endforeach()
  if(EXISTS ${FUZZ_DIR}/regressions/${name})
    list(APPEND seeds ${FUZZ_DIR}/regressions/${name})
  endif()
  if(FLOTILLA_FUZZ)
    target_link_options(${exe} PRIVATE -fsanitize=fuzzer)
    # New inputs go to the build tree's corpus (the first directory), never
    # into the sources; a crash is written to artifacts/ and fails the test.
    set(work ${CMAKE_CURRENT_BINARY_DIR}/corpus/${name})
    file(MAKE_DIRECTORY ${work} ${CMAKE_CURRENT_BINARY_DIR}/artifacts)
    add_test(NAME fuzz_${name}
             COMMAND ${exe} -max_total_time=${FLOTILLA_FUZZ_SECONDS} -timeout=20 -rss_limit_mb=2560
                     -print_final_stats=1 -artifact_prefix=${CMAKE_CURRENT_BINARY_DIR}/artifacts/${name}-
                     ${work} ${seeds})
    set_tests_properties(fuzz_${name} PROPERTIES LABELS fuzz TIMEOUT 300)
  else()
    target_sources(${exe} PRIVATE replay_main.cc)
    add_test(NAME fuzz_regression_${name} COMMAND ${exe} ${seeds})
    set_tests_properties(fuzz_regression_${name} PROPERTIES LABELS fuzz TIMEOUT 300)
  endif()
endfunction()

flotilla_fuzz(target LIBS flotilla_io SEEDS deploy/targets)
flotilla_fuzz(ruleset LIBS flotilla_io SEEDS deploy/rulesets)
flotilla_fuzz(scenario LIBS flotilla_io SEEDS deploy/scenarios)
flotilla_fuzz(run_plan LIBS flotilla_io)
flotilla_fuzz(intervention LIBS flotilla_io)
flotilla_fuzz(history LIBS flotilla_io)
flotilla_fuzz(flow_csv LIBS flotilla_io)
flotilla_fuzz(track_csv LIBS flotilla_io)
flotilla_fuzz(mcap LIBS flotilla_io flotilla_monitor)
flotilla_fuzz(agent_samples LIBS flotilla_io flotilla_sample_checks)
flotilla_fuzz(world_samples LIBS flotilla_io flotilla_sample_checks)
