# Writes OUT, the C source of the build's provenance (src/version.h), at every
# build: the git commit is read now, not when CMake was configured, so that a
# rebuild after a commit or an edit names the source it was built from. The
# file is rewritten only when its text changes (no needless relinks).
execute_process(COMMAND git describe --always --dirty --tags
  WORKING_DIRECTORY ${SRC} OUTPUT_VARIABLE git OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT git)
  set(git "unknown")
endif()
set(text "/* Written by cmake/version.cmake at build time. */\n#include \"version.h\"\n\n")
string(APPEND text "const char esh_version[] = \"${VERSION}\";\n")
string(APPEND text "const char esh_git[] = \"${git}\";\n")
string(APPEND text "const char esh_flags[] = \"${FLAGS}\";\n")
if(EXISTS ${OUT})
  file(READ ${OUT} old)
endif()
if(NOT "${old}" STREQUAL "${text}")
  file(WRITE ${OUT} "${text}")
endif()
