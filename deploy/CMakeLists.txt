# deploy/, by purpose; each folder a library, arrows only downward:
#   cli -> study -> launch -> report -> io
# io: the files users write and runs leave; report: what the commands print
# and write of a synthesis, a simulation and a run; launch: one run of
# processes on one host or several; study: runs and sweeps of them; cli: the
# commands and the programs' mains.
add_subdirectory(io)
add_subdirectory(report)
add_subdirectory(launch)
add_subdirectory(study)
add_subdirectory(cli)

# Every deploy library, for the tests and benchmarks that drive the commands.
add_library(flotilla_deploy INTERFACE)
target_link_libraries(flotilla_deploy INTERFACE flotilla_cli flotilla_study flotilla_launch flotilla_report flotilla_io)

configure_file(cyclonedds.xml ${CMAKE_BINARY_DIR}/bin/cyclonedds.xml COPYONLY)
