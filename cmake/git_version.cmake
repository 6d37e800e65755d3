# Run at every build (target hdz_git_version): writes OUT, a source that returns the
# `git describe` of the source tree SRC, and touches it only when the text changes, so a commit
# rebuilds one small file and relinks instead of leaving a stale version in the programs.
execute_process(COMMAND git describe --always --dirty --tags
                WORKING_DIRECTORY ${SRC} OUTPUT_VARIABLE v
                OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT v)
  set(v "unknown")
endif()
set(text "// Generated at build time by cmake/git_version.cmake; do not edit.\n#include \"hdz/config.hpp\"\nconst char* hdz::git_version() { return \"${v}\"; }\n")
set(old "")
if(EXISTS ${OUT})
  file(READ ${OUT} old)
endif()
if(NOT old STREQUAL text)
  file(WRITE ${OUT} "${text}")
endif()
