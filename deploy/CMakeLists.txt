# Launching: file formats as the user writes them, and the `flotilla` command.
add_library(flotilla_deploy STATIC
  atomic_file.cc
  check_command.cc
  dds_config.cc
  domain_lease.cc
  flow_command.cc
  flow_io.cc
  history_io.cc
  interrupt.cc
  monitor_command.cc
  numeric_csv.cc
  process_group.cc
  process_main.cc
  program_dir.cc
  progress_bar.cc
  replay_command.cc
  run_command.cc
  host_limits.cc
  ruleset_check.cc
  run_observer.cc
  run_summary.cc
  run_plan.cc
  ruleset_io.cc
  scenario_io.cc
  sim_command.cc
  sim_recording.cc
  synth_command.cc
  swarm_json.cc
  tank_io.cc
  synth_report.cc
  target_io.cc
  textproto.cc
  track_io.cc
)
target_include_directories(flotilla_deploy PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(flotilla_deploy PUBLIC
  flotilla_monitor_app flotilla_monitor flotilla_world_dds flotilla_agent_dds flotilla_world flotilla_synth flotilla_proto
  spdlog::spdlog CLI11::CLI11 nlohmann_json::nlohmann_json)
flotilla_warnings(flotilla_deploy)

# The three programs sit side by side in bin/, with the DDS configuration,
# so that `flotilla run` finds the others next to itself.
add_executable(flotilla main.cc)
target_link_libraries(flotilla PRIVATE flotilla_deploy)
flotilla_warnings(flotilla)
add_executable(flotilla-agent agent_main.cc)
target_link_libraries(flotilla-agent PRIVATE flotilla_deploy)
flotilla_warnings(flotilla-agent)
add_executable(flotilla-world world_main.cc)
target_link_libraries(flotilla-world PRIVATE flotilla_deploy)
flotilla_warnings(flotilla-world)
add_executable(flotilla-monitor monitor_main.cc)
target_link_libraries(flotilla-monitor PRIVATE flotilla_deploy)
flotilla_warnings(flotilla-monitor)
set_target_properties(flotilla flotilla-agent flotilla-world flotilla-monitor PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
configure_file(cyclonedds.xml ${CMAKE_BINARY_DIR}/bin/cyclonedds.xml COPYONLY)
