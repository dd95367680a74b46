# Environments and time: the well-mixed and tank world models, the in-process
# discrete-event simulation, and later the flotilla-world DDS adapter.
add_library(flotilla_world INTERFACE)
target_link_libraries(flotilla_world INTERFACE flotilla_agent)
