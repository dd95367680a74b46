# flotilla_warnings(<target>): warnings on, and errors, for flotilla's own code only.
# Generated code (protoc, idlc) is compiled in separate targets without -Werror.
function(flotilla_warnings target)
  target_compile_options(${target} PRIVATE
    $<$<COMPILE_LANGUAGE:CXX>:-Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Werror>
    $<$<COMPILE_LANGUAGE:C>:-Wall -Wextra -Werror>)
endfunction()
