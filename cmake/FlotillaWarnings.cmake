# flotilla_warnings(<target>): warnings on for flotilla's own code only, and
# errors where FLOTILLA_WERROR is on (the presets and CI): a user's compiler
# or build type (GCC's -O3 false positives) never fails a build for a warning.
# Generated code (protoc, idlc) is compiled in separate targets without them.
function(flotilla_warnings target)
  set(werror "")
  if(FLOTILLA_WERROR)
    set(werror -Werror)
  endif()
  # GCC 12 at -O3 (Release) reports -Wrestrict inside libstdc++'s own
  # operator+ for every "literal" + std::string (GCC bug 105329, fixed in 13):
  # a false positive in the standard library, not in our code.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_GREATER_EQUAL 12
     AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
    list(APPEND werror -Wno-restrict)
  endif()
  target_compile_options(${target} PRIVATE
    $<$<COMPILE_LANGUAGE:CXX>:-Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor ${werror}>
    $<$<COMPILE_LANGUAGE:C>:-Wall -Wextra ${werror}>)
endfunction()
