# File formats as the user writes them (targets, rulesets, scenarios, plans,
# histories, flow fields, tracks): what the commands and the fuzz targets read.
add_library(flotilla_files STATIC
  atomic_file.cc
  flow_io.cc
  history_io.cc
  hosts_io.cc
  numeric_csv.cc
  ruleset_check.cc
  ruleset_io.cc
  run_plan.cc
  scenario_io.cc
  tank_io.cc
  target_io.cc
  textproto.cc
  track_io.cc
)
target_include_directories(flotilla_files PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(flotilla_files PUBLIC flotilla_world flotilla_agent flotilla_synth flotilla_proto flotilla_bus)
flotilla_warnings(flotilla_files)

# What the commands run, print and read back of a synthesis, a simulation
# and a run, shared with the Python module (python/).
add_library(flotilla_reports STATIC
  recording_history_io.cc
  sim_ensemble.cc
  sim_json.cc
  synth_report.cc
)
target_include_directories(flotilla_reports PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(flotilla_reports PUBLIC flotilla_files flotilla_monitor flotilla_world flotilla_synth)
flotilla_warnings(flotilla_reports)

# Launching: the `flotilla` command and the programs it starts.
add_library(flotilla_deploy STATIC
  check_command.cc
  cli_checks.cc
  dds_config.cc
  delay_honesty.cc
  domain_lease.cc
  flow_command.cc
  host_command.cc
  host_stream.cc
  interrupt.cc
  monitor_command.cc
  process_group.cc
  process_main.cc
  program_dir.cc
  received_files.cc
  remote_host.cc
  world_process.cc
  progress_bar.cc
  replay_command.cc
  run_command.cc
  host_limits.cc
  run_observer.cc
  run_security.cc
  run_summary.cc
  sim_command.cc
  sim_recording.cc
  sweep.cc
  run_study.cc
  study_agents.cc
  study_figures.cc
  synth_command.cc
  swarm_json.cc
)
target_include_directories(flotilla_deploy PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(flotilla_deploy PUBLIC
  flotilla_reports flotilla_files flotilla_monitor_app flotilla_monitor flotilla_world_dds flotilla_agent_dds flotilla_world flotilla_synth flotilla_proto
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
