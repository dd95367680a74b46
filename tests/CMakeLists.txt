# FLOTILLA_FUZZ without the sanitizer build: the fuzz targets only.
if(FLOTILLA_FUZZ AND NOT FLOTILLA_SANITIZE)
  add_subdirectory(fuzz)
  return()
endif()

find_package(GTest REQUIRED)
include(GoogleTest)

# flotilla_test(<name> SOURCES ... LIBS ... [PROPERTIES ...]): one GoogleTest
# binary, discovered by ctest; PROPERTIES are set on each of its tests.
function(flotilla_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS;PROPERTIES" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main)
  flotilla_warnings(${name})
  target_compile_definitions(${name} PRIVATE FLOTILLA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  if(FLOTILLA_SANITIZE)
    target_compile_definitions(${name} PRIVATE FLOTILLA_SANITIZED)  # tests/test_sizes.h
  endif()
  if(T_PROPERTIES)
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES ${T_PROPERTIES})
  else()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
  endif()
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
  SOURCES idl/proto_roundtrip_test.cc idl/dds_roundtrip_test.cc idl/mirror_test.cc idl/instance_end_test.cc
  LIBS flotilla_proto flotilla_idl flotilla_bus flotilla_mirror CycloneDDS::ddsc)

flotilla_test(deploy_tests
  SOURCES deploy/target_io_test.cc deploy/ruleset_io_test.cc deploy/cli_test.cc deploy/sim_cli_test.cc deploy/run_cli_test.cc deploy/flow_cli_test.cc
          deploy/monitor_cli_test.cc deploy/run_security_test.cc deploy/delay_honesty_test.cc deploy/hosts_io_test.cc
          deploy/host_session_test.cc deploy/received_files_test.cc deploy/run_pace_test.cc deploy/slurm_array_test.cc
          deploy/schedule_io_test.cc
  LIBS flotilla_deploy)
target_compile_definitions(deploy_tests PRIVATE FLOTILLA_BIN="$<TARGET_FILE:flotilla>")
add_dependencies(deploy_tests flotilla flotilla-agent)

if(FLOTILLA_BUILD_BENCH)
  add_subdirectory(bench)
endif()

# The fuzz targets: fuzzers under FLOTILLA_FUZZ, otherwise regression tests
# over their corpora.
add_subdirectory(fuzz)

flotilla_test(world_tests
  SOURCES world/microscopic_test.cc world/micro_events_test.cc world/agent_world_test.cc world/latch_table_test.cc world/tank_test.cc world/history_test.cc world/worker_pool_test.cc
  LIBS flotilla_world)

# The agent level against the microscopic model as distributions (KS).
flotilla_test(world_statistical_tests
  SOURCES world/agent_vs_micro_test.cc
  LIBS flotilla_world
  PROPERTIES LABELS statistical)

flotilla_test(monitor_tests
  SOURCES monitor/tracker_test.cc monitor/frames_test.cc monitor/web_server_test.cc monitor/mcap_test.cc
          monitor/replay_test.cc monitor/recording_history_test.cc monitor/line_plot_test.cc monitor/loss_hold_test.cc
  LIBS flotilla_monitor_app flotilla_synth)

flotilla_test(agent_tests
  SOURCES agent/link_model_test.cc agent/controller_test.cc agent/sim_clock_test.cc agent/sample_limits_test.cc
          agent/locked_protocol_test.cc agent/intervention_test.cc
  LIBS flotilla_agent flotilla_synth)

# The swarm of processes end to end. Each test starts 25 processes; they run
# one at a time (RESOURCE_LOCK), so that two swarms never share the 2 cores.
# They start first (COST): with the lock, only one slot can run them, and the
# other takes the in-process tests beside them rather than after them.
flotilla_test(swarm_tests
  SOURCES swarm/swarm_test.cc
  LIBS flotilla_deploy flotilla_bus
  PROPERTIES RESOURCE_LOCK swarm LABELS swarm TIMEOUT 600 COST 1000)
target_compile_definitions(swarm_tests PRIVATE FLOTILLA_BIN="$<TARGET_FILE:flotilla>")
add_dependencies(swarm_tests flotilla flotilla-agent flotilla-world flotilla-monitor)

# Hostile peers on a running swarm's domain: a rogue participant, a second run.
flotilla_test(hostile_tests
  SOURCES swarm/hostile_test.cc
  LIBS flotilla_deploy flotilla_bus
  PROPERTIES RESOURCE_LOCK swarm LABELS swarm TIMEOUT 600 COST 1000)
target_compile_definitions(hostile_tests PRIVATE FLOTILLA_BIN="$<TARGET_FILE:flotilla>")
add_dependencies(hostile_tests flotilla flotilla-agent flotilla-world flotilla-monitor)

# The fault matrix: a third of the agents killed, the launcher killed, a
# full disk, a taken DDS port, two runs started at once.
flotilla_test(fault_tests
  SOURCES swarm/fault_test.cc
  LIBS flotilla_deploy flotilla_bus
  PROPERTIES RESOURCE_LOCK swarm LABELS swarm TIMEOUT 600 COST 1000)
target_compile_definitions(fault_tests PRIVATE FLOTILLA_BIN="$<TARGET_FILE:flotilla>")
add_dependencies(fault_tests flotilla flotilla-agent flotilla-world flotilla-monitor)

# Interventions on a running swarm: a schedule in virtual and in real time.
flotilla_test(intervention_tests
  SOURCES swarm/intervention_test.cc
  LIBS flotilla_deploy flotilla_bus
  PROPERTIES RESOURCE_LOCK swarm LABELS swarm TIMEOUT 600 COST 1000)
target_compile_definitions(intervention_tests PRIVATE FLOTILLA_BIN="$<TARGET_FILE:flotilla>")
add_dependencies(intervention_tests flotilla flotilla-agent flotilla-world flotilla-monitor)

# One swarm over three hosts: network namespaces with an sshd each (root
# only; skipped, and said, elsewhere).
flotilla_test(hosts_tests
  SOURCES swarm/hosts_test.cc
  LIBS flotilla_deploy flotilla_bus
  PROPERTIES RESOURCE_LOCK swarm LABELS swarm TIMEOUT 600 COST 1000)
target_compile_definitions(hosts_tests PRIVATE FLOTILLA_BIN="$<TARGET_FILE:flotilla>")
add_dependencies(hosts_tests flotilla flotilla-agent flotilla-world flotilla-monitor)

# Studies as Slurm job arrays on a cluster of the test's own (munge,
# slurmctld and slurmd started by the test; root only, skipped elsewhere).
flotilla_test(slurm_tests
  SOURCES swarm/slurm_test.cc
  LIBS flotilla_deploy
  PROPERTIES RESOURCE_LOCK swarm LABELS swarm TIMEOUT 600 COST 1000)
target_compile_definitions(slurm_tests PRIVATE FLOTILLA_BIN="$<TARGET_FILE:flotilla>")
add_dependencies(slurm_tests flotilla flotilla-agent flotilla-world flotilla-monitor)
if(FLOTILLA_PYTHON)
  # flotilla.Study reads the array's study as any other.
  target_compile_definitions(slurm_tests PRIVATE FLOTILLA_PYTHON_RUN="PYTHONDONTWRITEBYTECODE=1 PYTHONPATH=${PROJECT_BINARY_DIR}/python ${FLOTILLA_PYTHON_EXECUTABLE}")
  add_dependencies(slurm_tests flotilla_python)
endif()

# Processes against the in-process agent level (statistical; 30 swarm runs).
flotilla_test(swarm_compare_tests
  SOURCES swarm/compare_test.cc
  LIBS flotilla_deploy
  PROPERTIES RESOURCE_LOCK swarm LABELS statistical TIMEOUT 900 COST 1000)
target_compile_definitions(swarm_compare_tests PRIVATE FLOTILLA_BIN="$<TARGET_FILE:flotilla>")
add_dependencies(swarm_compare_tests flotilla flotilla-agent flotilla-world)

# docs/cli.md is what the command line declares: regenerated and compared.
add_test(NAME cli_doc
  COMMAND bash -c "diff -u ${PROJECT_SOURCE_DIR}/docs/cli.md <(bash ${PROJECT_SOURCE_DIR}/deploy/cli_doc.sh $<TARGET_FILE:flotilla>) || { echo 'docs/cli.md has drifted from the command line: deploy/cli_doc.sh build/default/bin/flotilla > docs/cli.md'; exit 1; }")
set_tests_properties(cli_doc PROPERTIES LABELS docs)
add_test(NAME docs_links COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/docs_links.py ${PROJECT_SOURCE_DIR})
set_tests_properties(docs_links PROPERTIES LABELS docs)

# Fast DDS on the bus: types from the same IDL by fastddsgen (generated code
# is not ours: no -Werror).
find_package(fastcdr REQUIRED)
find_package(fastrtps REQUIRED)
find_program(FASTDDSGEN fastddsgen REQUIRED)
set(FASTDDS_GEN_DIR ${CMAKE_CURRENT_BINARY_DIR}/fastdds_gen)
add_custom_command(
  OUTPUT ${FASTDDS_GEN_DIR}/flotilla.cxx ${FASTDDS_GEN_DIR}/flotillaPubSubTypes.cxx
  COMMAND ${CMAKE_COMMAND} -E make_directory ${FASTDDS_GEN_DIR}
  COMMAND ${FASTDDSGEN} -replace -d ${FASTDDS_GEN_DIR} ${PROJECT_SOURCE_DIR}/idl/flotilla.idl
  DEPENDS ${PROJECT_SOURCE_DIR}/idl/flotilla.idl
  COMMENT "fastddsgen idl/flotilla.idl")
add_executable(fastdds_status_reader interop/fastdds_status_reader.cc
  ${FASTDDS_GEN_DIR}/flotilla.cxx ${FASTDDS_GEN_DIR}/flotillaPubSubTypes.cxx)
target_include_directories(fastdds_status_reader PRIVATE ${FASTDDS_GEN_DIR})
target_link_libraries(fastdds_status_reader PRIVATE fastrtps fastcdr)
target_compile_definitions(swarm_tests PRIVATE FASTDDS_READER="$<TARGET_FILE:fastdds_status_reader>")
add_dependencies(swarm_tests fastdds_status_reader)

# The dashboard in a real browser: Debian's chromium driven by playwright-core
# (tests/e2e, installed by deploy/setup.sh), against real swarms.
find_program(NODE node REQUIRED)
add_test(NAME dashboard_e2e COMMAND ${NODE} --test ${CMAKE_CURRENT_SOURCE_DIR}/e2e/dashboard.test.mjs)
add_test(NAME recording_e2e COMMAND ${NODE} --test ${CMAKE_CURRENT_SOURCE_DIR}/e2e/recording.test.mjs)
set_tests_properties(recording_e2e PROPERTIES
  ENVIRONMENT "FLOTILLA_BIN=$<TARGET_FILE:flotilla>"
  RESOURCE_LOCK swarm LABELS "e2e;swarm" TIMEOUT 600 COST 1000)
add_test(NAME replay_e2e COMMAND ${NODE} --test ${CMAKE_CURRENT_SOURCE_DIR}/e2e/replay.test.mjs)
set_tests_properties(replay_e2e PROPERTIES
  ENVIRONMENT "FLOTILLA_BIN=$<TARGET_FILE:flotilla>;FLOTILLA_E2E_OUT=${CMAKE_CURRENT_BINARY_DIR}/e2e-output"
  RESOURCE_LOCK swarm LABELS "e2e;swarm" TIMEOUT 600 COST 1000)
add_test(NAME foxglove_e2e COMMAND ${NODE} --test ${CMAKE_CURRENT_SOURCE_DIR}/e2e/foxglove.test.mjs)
set_tests_properties(foxglove_e2e PROPERTIES
  ENVIRONMENT "FLOTILLA_BIN=$<TARGET_FILE:flotilla>"
  RESOURCE_LOCK swarm LABELS "e2e;swarm" TIMEOUT 600 COST 1000)
set_tests_properties(dashboard_e2e PROPERTIES
  ENVIRONMENT "FLOTILLA_BIN=$<TARGET_FILE:flotilla>;FLOTILLA_E2E_OUT=${CMAKE_CURRENT_BINARY_DIR}/e2e-output"
  RESOURCE_LOCK swarm LABELS "e2e;swarm" TIMEOUT 900 COST 1000)

# The Python module (python/) under pytest, against the command line's own
# output for the same seeds, and the examples on small sizes; the run and
# study folders of real swarms (tests/python/swarm) one swarm at a time.
if(FLOTILLA_PYTHON)
  set(FLOTILLA_PYTEST_ENV
    "PYTHONDONTWRITEBYTECODE=1;PYTHONPATH=${PROJECT_BINARY_DIR}/python;FLOTILLA_BIN=$<TARGET_FILE:flotilla>;FLOTILLA_SOURCE_DIR=${PROJECT_SOURCE_DIR};MPLBACKEND=Agg")
  add_test(NAME python_tests
    COMMAND ${FLOTILLA_PYTHON_EXECUTABLE} -m pytest -q -p no:cacheprovider --ignore=${CMAKE_CURRENT_SOURCE_DIR}/python/swarm
            ${CMAKE_CURRENT_SOURCE_DIR}/python)
  set_tests_properties(python_tests PROPERTIES ENVIRONMENT "${FLOTILLA_PYTEST_ENV}" LABELS python TIMEOUT 300)
  add_test(NAME python_swarm_tests
    COMMAND ${FLOTILLA_PYTHON_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python/swarm)
  set_tests_properties(python_swarm_tests PROPERTIES ENVIRONMENT "${FLOTILLA_PYTEST_ENV}"
    RESOURCE_LOCK swarm LABELS "python;swarm" TIMEOUT 600 COST 1000)
endif()
