# Observation: assembly tracking, recording and replay, the dashboard.
add_library(flotilla_monitor INTERFACE)
target_link_libraries(flotilla_monitor INTERFACE flotilla_world)
