# Runs a comparison program's smoke case and checks what it computed, not only its exit status:
# each CHECKS entry "key=reference:relative_tolerance" is looked up as "key value" in the program's
# output; a missing key, a non-finite value or one outside the band fails the test. The references
# are the values printed at 1 and 2 threads (identical to the digits printed); the bands leave room
# for the last printed digit and for another backend's round-off only.
#
#   cmake -DCMD="prog;arg;..." -DCHECKS="ke=1.73e-07:1e-5;grains=600:0" -P check_smoke.cmake
execute_process(COMMAND ${CMD} OUTPUT_VARIABLE out ERROR_VARIABLE err RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "smoke: ${CMD} exited with ${rc}\n${out}\n${err}")
endif()
foreach(check ${CHECKS})
  string(REGEX MATCH "^([A-Za-z_0-9]+)=([^:]+):(.+)$" _ "${check}")
  set(key ${CMAKE_MATCH_1})
  set(ref ${CMAKE_MATCH_2})
  set(tol ${CMAKE_MATCH_3})
  string(REGEX MATCH "(^|[ \n])${key} ([^ \n]+)" _ "${out}")
  if(NOT CMAKE_MATCH_2)
    message(FATAL_ERROR "smoke: '${key}' not printed by ${CMD}\n${out}")
  endif()
  set(val ${CMAKE_MATCH_2})
  string(TOLOWER "${val}" lval)
  if(lval MATCHES "nan|inf" OR NOT val MATCHES "^[-+]?[0-9.]+([eE][-+]?[0-9]+)?$")
    message(FATAL_ERROR "smoke: ${key} = ${val} is not a finite number")
  endif()
  # CMake has no floating-point arithmetic; awk (part of every Debian base system) compares.
  execute_process(COMMAND awk -v v=${val} -v r=${ref} -v t=${tol}
                          "BEGIN { d = v - r; if (d < 0) d = -d; s = r < 0 ? -r : r; exit (d <= t * s) ? 0 : 1 }"
                  RESULT_VARIABLE bad)
  if(NOT bad EQUAL 0)
    message(FATAL_ERROR "smoke: ${key} = ${val}, expected ${ref} within ${tol} (relative)")
  endif()
  message(STATUS "smoke: ${key} = ${val} (reference ${ref}, band ${tol})")
endforeach()
