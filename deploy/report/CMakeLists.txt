# What the commands run, print and read back of a synthesis, a simulation
# and a run (shared with the Python module): ensembles, their JSON, a
# run's summary and report, the world's and agents' reports, a recording's
# history, a run's description for the monitor.
add_library(flotilla_report STATIC
  delay_honesty.cc
  recording_history_io.cc
  run_description.cc
  run_summary.cc
  sim_ensemble.cc
  sim_json.cc
  sim_recording.cc
  swarm_json.cc
  synth_report.cc
)
target_include_directories(flotilla_report PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(flotilla_report PUBLIC flotilla_io flotilla_monitor flotilla_world flotilla_synth
  nlohmann_json::nlohmann_json)
flotilla_warnings(flotilla_report)
# Compiled alone: the robot and world processes link them (deploy/cli/CMakeLists.txt).
set_source_files_properties(swarm_json.cc PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
