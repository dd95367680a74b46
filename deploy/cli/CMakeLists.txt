# The `flotilla` command (one file a command) and the mains of the programs
# it starts: flotilla-world, flotilla-agent, flotilla-monitor.
add_library(flotilla_cli STATIC
  check_command.cc
  cli_checks.cc
  ctl_command.cc
  flow_command.cc
  monitor_command.cc
  process_main.cc
  setup_flags.cc
  progress_bar.cc
  replay_command.cc
  run_command.cc
  sim_command.cc
  synth_command.cc
)
target_include_directories(flotilla_cli PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(flotilla_cli PUBLIC flotilla_study flotilla_launch flotilla_report flotilla_io
  spdlog::spdlog CLI11::CLI11 nlohmann_json::nlohmann_json)
flotilla_warnings(flotilla_cli)

# The four programs sit side by side in bin/, with the DDS configuration,
# so that `flotilla run` finds the others next to itself.
add_executable(flotilla main.cc)
# What the robot and world processes take from the libraries, each file
# compiled alone: a unity unit would bring its neighbours along (the
# dashboard's civetweb, Bullet, the recorder's zstd) into every robot
# process, to be loaded and relocated at each of its starts.
set_source_files_properties(process_main.cc PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
add_executable(flotilla-agent agent_main.cc)
add_executable(flotilla-world world_main.cc)
add_executable(flotilla-monitor monitor_main.cc)
foreach(program flotilla flotilla-agent flotilla-world flotilla-monitor)
  target_link_libraries(${program} PRIVATE flotilla_cli)
  flotilla_warnings(${program})
endforeach()
set_target_properties(flotilla flotilla-agent flotilla-world flotilla-monitor PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
