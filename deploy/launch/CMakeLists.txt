# One run of processes: the launcher's stages (launch.h: prepare, start,
# watch, stop, run_once), child processes, the domain lease, the DDS
# configurations and security, the run's observer, remote hosts over ssh
# and their supervisor (flotilla host), files coming back.
add_library(flotilla_launch STATIC
  capture.cc
  dds_config.cc
  domain_lease.cc
  host_command.cc
  host_limits.cc
  host_stream.cc
  interrupt.cc
  launch.cc
  prepare.cc
  process_group.cc
  program_dir.cc
  received_files.cc
  remote_host.cc
  run_control_client.cc
  run_observer.cc
  run_pace.cc
  run_once.cc
  run_security.cc
  slurm_hosts.cc
  spawn_pacing.cc
  start.cc
  stop.cc
  watch.cc
  world_process.cc
)
target_include_directories(flotilla_launch PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(flotilla_launch PUBLIC flotilla_report flotilla_io flotilla_monitor_app flotilla_world_dds
  flotilla_agent_dds flotilla_bus spdlog::spdlog nlohmann_json::nlohmann_json)
flotilla_warnings(flotilla_launch)
# Compiled alone: the robot and world processes link them (deploy/cli/CMakeLists.txt).
set_source_files_properties(interrupt.cc run_security.cc PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
