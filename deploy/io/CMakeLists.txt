# The files users write (targets, rulesets, scenarios, hosts, flow fields,
# tracks) and those runs leave (plans, histories), read with file:line:col
# errors; atomic writes; the exit codes every command shares.
add_library(flotilla_io STATIC
  atomic_file.cc
  flow_io.cc
  history_io.cc
  hosts_io.cc
  numeric_csv.cc
  ruleset_check.cc
  ruleset_io.cc
  run_plan.cc
  scenario_io.cc
  schedule_io.cc
  tank_io.cc
  target_io.cc
  textproto.cc
  track_io.cc
)
target_include_directories(flotilla_io PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(flotilla_io PUBLIC flotilla_world flotilla_agent flotilla_synth flotilla_proto flotilla_bus)
flotilla_warnings(flotilla_io)
# Compiled alone: the robot and world processes link them (deploy/cli/CMakeLists.txt).
set_source_files_properties(atomic_file.cc run_plan.cc schedule_io.cc PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
