# The sanitizer builds' canaries (canary.cpp, docs/sanitizers.md): each test commits the error
# its build's sanitizer is there to catch and passes only on the sanitizer's report, so a build
# whose instrumentation is off or does not stop the program fails here. Label "sanitizer".
add_executable(sanitizer_canary canary.cpp)
target_link_libraries(sanitizer_canary PRIVATE hdz::run hdz_warnings)
set_target_properties(sanitizer_canary PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
function(hdz_canary name mode report)  # report: the text the sanitizer must print; "" = run clean
  add_test(NAME SanitizerCanary.${name} COMMAND sanitizer_canary ${mode})
  set_tests_properties(SanitizerCanary.${name} PROPERTIES LABELS sanitizer ENVIRONMENT OMP_NUM_THREADS=1)
  if(report)
    set_tests_properties(SanitizerCanary.${name} PROPERTIES PASS_REGULAR_EXPRESSION "${report}")
  endif()
endfunction()
if(HDZ_SANITIZE STREQUAL "address")
  hdz_canary(ViewOverrunIsReported view-overrun "ERROR: AddressSanitizer: heap-buffer-overflow")
  hdz_canary(SignedOverflowIsReported signed-overflow "runtime error: signed integer overflow")
elseif(HDZ_SANITIZE STREQUAL "thread")
  hdz_canary(UndeclaredConflictIsReported race "WARNING: ThreadSanitizer: data race")
  hdz_canary(DeclaredConflictIsClean no-race "")
endif()
