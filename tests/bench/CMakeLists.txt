# Benchmarks: harnesses that print figures. Not run by ctest.
add_executable(synth_bench synth_bench.cc)
target_link_libraries(synth_bench PRIVATE flotilla_synth)
flotilla_warnings(synth_bench)
