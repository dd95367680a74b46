# The robot controller (transport-free core, link emulation) and, later, the
# flotilla-agent DDS adapter. Depends on synth only.
add_library(flotilla_agent INTERFACE)
target_link_libraries(flotilla_agent INTERFACE flotilla_synth)
