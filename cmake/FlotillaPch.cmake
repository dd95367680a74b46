# Precompiled headers for the targets whose files spend most of their
# compile time parsing the same third-party headers: CLI11, nlohmann-json,
# spdlog and protobuf take 3 to 8 s each to parse, and a command's file
# parses all four (flotilla_deploy: 18.7 s a file, 7.2 s of it parsing).
# CI builds twice from a fresh clone on 2 cores, so this is CI time.
option(FLOTILLA_PCH "Precompile the heaviest third-party headers" ON)

set(FLOTILLA_PCH_COMMON
  <algorithm> <chrono> <filesystem> <functional> <map> <memory> <optional> <string> <vector>
  <google/protobuf/message.h> <google/protobuf/text_format.h> <nlohmann/json.hpp> <spdlog/spdlog.h>)

# flotilla_pch(<target> [headers...]): the common headers and these,
# precompiled once for the target (which links what they need).
function(flotilla_pch target)
  flotilla_pch_only(${target} ${FLOTILLA_PCH_COMMON} ${ARGN})
endfunction()

# flotilla_pch_only(<target> headers...): only these.
function(flotilla_pch_only target)
  if(FLOTILLA_PCH)
    # C++ only: the C sources idlc generates are compiled into some targets.
    set(headers)
    foreach(h IN LISTS ARGN)
      string(REPLACE ">" "$<ANGLE-R>" h "${h}")  # a bare > would end the expression
      list(APPEND headers "$<$<COMPILE_LANGUAGE:CXX>:${h}>")
    endforeach()
    target_precompile_headers(${target} PRIVATE ${headers})
  endif()
endfunction()
