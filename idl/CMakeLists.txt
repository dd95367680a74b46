# Generated schema code. Compiled without flotilla's -Werror: it is not ours.

# Protobuf: targets, rulesets, scenarios, recordings (files people write and runs record).
add_library(flotilla_proto STATIC)
# foxglove/SceneUpdate.proto: the part of Foxglove's schemas recordings use.
protobuf_generate(TARGET flotilla_proto LANGUAGE cpp
                  PROTOS ${CMAKE_CURRENT_SOURCE_DIR}/flotilla.proto ${CMAKE_CURRENT_SOURCE_DIR}/foxglove/SceneUpdate.proto
                  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR} PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(flotilla_proto PUBLIC protobuf::libprotobuf)
target_include_directories(flotilla_proto PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
# protoc's files each define the same file-local tables: never one unit.
set_target_properties(flotilla_proto PROPERTIES UNITY_BUILD OFF)

# DDS topic types, for the DDS adapters only.
idlc_generate(TARGET flotilla_idl FILES ${CMAKE_CURRENT_SOURCE_DIR}/flotilla.idl
              WARNINGS no-implicit-extensibility)

# The DDS adapters' common layer: participant, topics with their QoS, partitions.
add_library(flotilla_bus STATIC bus.cc host_clock.cc sender.cc rejections.cc control_auth.cc)
target_include_directories(flotilla_bus PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(flotilla_bus PUBLIC flotilla_idl CycloneDDS::ddsc flotilla_synth spdlog::spdlog OpenSSL::Crypto)
flotilla_warnings(flotilla_bus)

# The Protobuf mirrors of the DDS types, both ways (recordings, replay).
add_library(flotilla_mirror STATIC mirror.cc)
target_include_directories(flotilla_mirror PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(flotilla_mirror PUBLIC flotilla_idl flotilla_proto)
flotilla_warnings(flotilla_mirror)
