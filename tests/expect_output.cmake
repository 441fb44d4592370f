# Runs a command and passes only when it exits 0 and its standard output
# matches the regular expression EXPECT (ctest's PASS_REGULAR_EXPRESSION alone
# would pass a command that prints the text and then fails). From add_test:
#   COMMAND ${CMAKE_COMMAND} -DEXPECT=REGEX -P expect_output.cmake PROGRAM ARGS...
# (no argument may hold a ';', which CMake reads as a list separator).
if(NOT DEFINED EXPECT)
  message(FATAL_ERROR "expect_output.cmake: -DEXPECT=REGEX is needed")
endif()
# The command is every argument after the one that follows -P (this script).
set(cmd)
set(after_script FALSE)
set(prev "")
math(EXPR last "${CMAKE_ARGC} - 1")
foreach(i RANGE ${last})
  if(after_script)
    list(APPEND cmd "${CMAKE_ARGV${i}}")
  elseif(prev STREQUAL "-P")
    set(after_script TRUE)
  endif()
  set(prev "${CMAKE_ARGV${i}}")
endforeach()
if(NOT cmd)
  message(FATAL_ERROR "expect_output.cmake: no command to run")
endif()
execute_process(COMMAND ${cmd} RESULT_VARIABLE status OUTPUT_VARIABLE out ERROR_VARIABLE err)
message("${out}${err}")
if(NOT status STREQUAL "0")
  message(FATAL_ERROR "exit status ${status}, not 0: ${cmd}")
endif()
if(NOT out MATCHES "${EXPECT}")
  message(FATAL_ERROR "the output does not match '${EXPECT}': ${cmd}")
endif()
