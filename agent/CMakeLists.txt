# The robot: the transport-free controller core and the emulated link, and
# later the flotilla-agent DDS adapter. Depends on synth only; knows
# nothing of DDS outside the adapter.
add_library(flotilla_agent STATIC controller.cc locked_protocol.cc link_model.cc intervention.cc sample_limits.cc)
target_include_directories(flotilla_agent PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(flotilla_agent PUBLIC flotilla_synth)
flotilla_warnings(flotilla_agent)

# The flotilla-agent DDS adapter: hosts controllers on the bus.
# What a sample from the bus may say (agent/sample_checks.h): shared by the
# agent and world adapters and by the fuzz targets.
add_library(flotilla_sample_checks STATIC sample_checks.cc)
target_link_libraries(flotilla_sample_checks PUBLIC flotilla_agent flotilla_bus)
flotilla_warnings(flotilla_sample_checks)

add_library(flotilla_agent_dds STATIC robot_host_core.cc robot_effects.cc robot_interventions.cc robot_links.cc robot_rounds.cc robot_world.cc)
target_link_libraries(flotilla_agent_dds PUBLIC flotilla_agent flotilla_sample_checks flotilla_bus spdlog::spdlog)
flotilla_warnings(flotilla_agent_dds)
