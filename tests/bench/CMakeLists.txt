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
