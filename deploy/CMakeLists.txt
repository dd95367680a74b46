# Launching: file formats as the user writes them, and the `flotilla` command.
add_library(flotilla_deploy STATIC
  atomic_file.cc
  check_command.cc
  history_io.cc
  interrupt.cc
  progress_bar.cc
  ruleset_io.cc
  scenario_io.cc
  sim_command.cc
  synth_command.cc
  synth_report.cc
  target_io.cc
  textproto.cc
)
target_include_directories(flotilla_deploy PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(flotilla_deploy PUBLIC
  flotilla_monitor flotilla_world flotilla_synth flotilla_proto
  spdlog::spdlog CLI11::CLI11 nlohmann_json::nlohmann_json)
flotilla_warnings(flotilla_deploy)

add_executable(flotilla main.cc)
target_link_libraries(flotilla PRIVATE flotilla_deploy)
flotilla_warnings(flotilla)
