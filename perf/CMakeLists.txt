# Google Benchmark programs; each is also registered with ctest at a tiny size so it never rots.
# With HDZ_BENCH_SMOKE set each first runs its smoke checks (finite energies, counts conserved,
# a closed form or a stored reference within a stated band) and exits non-zero if one fails.
function(hdz_add_benchmark name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE hdz::core benchmark::benchmark hdz_warnings)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/perf)
  add_test(NAME ${name}_smoke COMMAND ${name} --benchmark_min_time=0.01)
  # HDZ_BENCH_SMOKE asks each benchmark for its smallest size.
  set_tests_properties(${name}_smoke PROPERTIES LABELS perf ENVIRONMENT HDZ_BENCH_SMOKE=1)
endfunction()
file(GLOB HDZ_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(src ${HDZ_BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  hdz_add_benchmark(${name} ${src})
endforeach()

# Side-by-side comparisons with their own programs (perf/compare_*/CMakeLists.txt).
file(GLOB HDZ_COMPARE_DIRS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/compare_*/CMakeLists.txt)
foreach(f ${HDZ_COMPARE_DIRS})
  get_filename_component(d ${f} DIRECTORY)
  add_subdirectory(${d})
endforeach()
