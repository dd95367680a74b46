# Environments and time: the well-mixed microscopic model and its ensembles;
# later the tank model, the discrete-event simulation and the flotilla-world
# DDS adapter. Knows nothing of DDS.
add_library(flotilla_world STATIC
  agent_world.cc
  assemblies.cc
  history.cc
  latch_table.cc
  run_recorder.cc
  update_due.cc
  well_mixed.cc
  flow_field.cc
  globe_track.cc
  hydrodynamics.cc
  connectors.cc
  tank.cc
  parallel_bullet.cc
  worker_pool.cc
  tank_model.cc
  ensemble.cc
  micro_events.cc
  micro_options.cc
  microscopic.cc
  swarm_state.cc
  world_report.cc
  yield_stats.cc
)
target_include_directories(flotilla_world PUBLIC ${PROJECT_SOURCE_DIR})
# Bullet in single precision (Debian's default build); pkg-config gives an
# imported target with absolute paths (toolchain.md section 5).
find_package(PkgConfig REQUIRED)
pkg_check_modules(BT REQUIRED IMPORTED_TARGET GLOBAL bullet)
target_link_libraries(flotilla_world PUBLIC flotilla_agent flotilla_synth Threads::Threads PRIVATE PkgConfig::BT)
flotilla_warnings(flotilla_world)

# The flotilla-world DDS adapter.
add_library(flotilla_world_dds STATIC world_host_core.cc world_controls.cc world_discovery.cc world_latches.cc world_relay.cc world_reporting.cc world_rounds.cc world_interventions.cc)
target_link_libraries(flotilla_world_dds PUBLIC flotilla_world flotilla_sample_checks flotilla_bus spdlog::spdlog)
flotilla_warnings(flotilla_world_dds)
