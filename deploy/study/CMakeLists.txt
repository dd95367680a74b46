# Studies: runs of processes over a sweep's values, one after another, side
# by side in child processes (each one RunOnce of the launcher) or as a
# Slurm job array; the sweep keys `sim` and `run` share, a study's figures,
# and the agent level beside them.
add_library(flotilla_study STATIC
  run_study.cc
  study_plan.cc
  side_by_side.cc
  slurm_array.cc
  slurm_study.cc
  study_agents.cc
  study_figures.cc
  sweep.cc
)
target_include_directories(flotilla_study PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(flotilla_study PUBLIC flotilla_launch flotilla_report flotilla_io nlohmann_json::nlohmann_json)
flotilla_warnings(flotilla_study)
