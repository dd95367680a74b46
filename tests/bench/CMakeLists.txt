# Benchmarks: harnesses that print figures. Not run by ctest.
add_executable(synth_bench synth_bench.cc)
target_link_libraries(synth_bench PRIVATE flotilla_synth)
flotilla_warnings(synth_bench)

add_executable(micro_bench micro_bench.cc)
target_link_libraries(micro_bench PRIVATE flotilla_world)
flotilla_warnings(micro_bench)

add_executable(agent_bench agent_bench.cc)
target_link_libraries(agent_bench PRIVATE flotilla_world)
flotilla_warnings(agent_bench)

# Runs of the process swarm with their CPU, memory and ddsperf beside them.
add_library(flotilla_bench_swarm STATIC swarm_runs.cc)
target_include_directories(flotilla_bench_swarm PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(flotilla_bench_swarm PUBLIC flotilla_deploy)
target_compile_definitions(flotilla_bench_swarm PRIVATE FLOTILLA_BIN="$<TARGET_FILE:flotilla>" FLOTILLA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(flotilla_bench_swarm flotilla flotilla-agent flotilla-world)
flotilla_warnings(flotilla_bench_swarm)

add_executable(swarm_bench swarm_bench.cc)
target_link_libraries(swarm_bench PRIVATE flotilla_bench_swarm)
target_compile_definitions(swarm_bench PRIVATE FLOTILLA_BIN="$<TARGET_FILE:flotilla>" FLOTILLA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
flotilla_warnings(swarm_bench)

# The cost of robot processes on one host, size by size (and its SVG).
add_executable(scale_bench scale_bench.cc)
target_link_libraries(scale_bench PRIVATE flotilla_bench_swarm flotilla_monitor)
target_compile_definitions(scale_bench PRIVATE FLOTILLA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
flotilla_warnings(scale_bench)

add_executable(compare_bench compare_bench.cc)
target_include_directories(compare_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(compare_bench PRIVATE flotilla_deploy)
target_compile_definitions(compare_bench PRIVATE FLOTILLA_BIN="$<TARGET_FILE:flotilla>" FLOTILLA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(compare_bench flotilla flotilla-agent flotilla-world)
flotilla_warnings(compare_bench)

add_executable(tank_bench tank_bench.cc)
target_link_libraries(tank_bench PRIVATE flotilla_world PkgConfig::BT)
flotilla_warnings(tank_bench)

add_executable(recording_bench recording_bench.cc)
target_include_directories(recording_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(recording_bench PRIVATE flotilla_deploy)
target_compile_definitions(recording_bench PRIVATE FLOTILLA_BIN="$<TARGET_FILE:flotilla>" FLOTILLA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(recording_bench flotilla flotilla-agent flotilla-world flotilla-monitor)
flotilla_warnings(recording_bench)

add_executable(hosts_bench hosts_bench.cc)
target_include_directories(hosts_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(hosts_bench PRIVATE flotilla_deploy GTest::gtest)
target_compile_definitions(hosts_bench PRIVATE FLOTILLA_BIN="$<TARGET_FILE:flotilla>" FLOTILLA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(hosts_bench flotilla flotilla-agent flotilla-world)
flotilla_warnings(hosts_bench)

add_executable(host_files_bench host_files_bench.cc)
target_include_directories(host_files_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(host_files_bench PRIVATE flotilla_deploy)
flotilla_warnings(host_files_bench)
