# Observation: plots now; assembly tracking, recording and replay, and the
# dashboard later.
add_library(flotilla_monitor STATIC flow_plot.cc line_plot.cc yield_plot.cc)
target_include_directories(flotilla_monitor PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(flotilla_monitor PUBLIC flotilla_world)
flotilla_warnings(flotilla_monitor)
