# Observation. flotilla_monitor knows nothing of DDS or of the web: the
# plots, the tracker, the dashboard's scenes and their encoding.
add_library(flotilla_monitor STATIC
  bus_batch.cc
  crc32.cc
  flow_plot.cc
  frames.cc
  histogram.cc
  line_plot.cc
  loss_hold.cc
  mcap_reader.cc
  mcap_writer.cc
  observations.cc
  recorder.cc
  recording_history.cc
  replay.cc
  scene.cc
  scene_update.cc
  tracker.cc
  yield_plot.cc
)
target_include_directories(flotilla_monitor PUBLIC ${PROJECT_SOURCE_DIR})
find_package(PkgConfig REQUIRED)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)  # Debian's libzstd-dev
target_link_libraries(flotilla_monitor PUBLIC flotilla_world flotilla_proto nlohmann_json::nlohmann_json spdlog::spdlog
                      PRIVATE PkgConfig::ZSTD)
flotilla_warnings(flotilla_monitor)

# The dashboard's page, embedded in the programs.
set(FLOTILLA_WEB_FILES index.html style.css main.js frames.js colours.js tank_view.js assembly_view.js plots.js tables.js
    controls.js intervene.js)
set(FLOTILLA_WEB_DEPS)
foreach(f IN LISTS FLOTILLA_WEB_FILES)
  list(APPEND FLOTILLA_WEB_DEPS ${CMAKE_CURRENT_SOURCE_DIR}/web/${f})
endforeach()
string(REPLACE ";" "|" FLOTILLA_WEB_LIST "${FLOTILLA_WEB_FILES}")
add_custom_command(
  OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/web_assets.cc
  COMMAND ${CMAKE_COMMAND} -DOUT=${CMAKE_CURRENT_BINARY_DIR}/web_assets.cc -DROOT=${CMAKE_CURRENT_SOURCE_DIR}/web
          -DFILES=${FLOTILLA_WEB_LIST} -P ${PROJECT_SOURCE_DIR}/cmake/EmbedFiles.cmake
  DEPENDS ${FLOTILLA_WEB_DEPS} ${PROJECT_SOURCE_DIR}/cmake/EmbedFiles.cmake
  COMMENT "Embedding monitor/web"
  VERBATIM)

# The adapters: the bus (Cyclone DDS) and the web (civetweb), and the
# monitor that joins them to the tracker.
find_package(civetweb CONFIG REQUIRED)  # needs Debian's civetweb package (toolchain.md section 6)
add_library(flotilla_monitor_app STATIC bus_observer.cc bus_publisher.cc foxglove_endpoint.cc monitor.cc web_server.cc ${CMAKE_CURRENT_BINARY_DIR}/web_assets.cc)
target_link_libraries(flotilla_monitor_app PUBLIC flotilla_monitor flotilla_bus flotilla_mirror spdlog::spdlog PRIVATE flotilla_sample_checks civetweb::civetweb)
flotilla_warnings(flotilla_monitor_app)
