# Sanitizer builds (HDZ_SANITIZE; ./hdz build --sanitize[=thread] configures them in their own
# build directory, docs/sanitizers.md):
#   address  AddressSanitizer (with LeakSanitizer) + UndefinedBehaviorSanitizer, and libstdc++'s
#            checks (an empty std::optional dereferenced, a vector indexed past its end: memory
#            the object owns, which AddressSanitizer cannot see)
#   thread   ThreadSanitizer, for the host threads of the task graph's asynchronous parts
# The flags go on hdz_common, so every library, test and program is instrumented; the runtime's
# defaults and suppressions are compiled into every executable (sanitizer_defaults.cpp), so a
# test run by ctest, by hand or as a child process of another test behaves the same.
set(HDZ_SANITIZE "" CACHE STRING "Sanitizers: address (ASan + UBSan), thread (TSan) or empty")
set_property(CACHE HDZ_SANITIZE PROPERTY STRINGS "" address thread)
if(HDZ_SANITIZE STREQUAL "")
  return()
endif()
if(Kokkos_ENABLE_CUDA)
  message(FATAL_ERROR "HDZ_SANITIZE: the sanitizers are for the host build (OpenMP or serial)")
endif()
if(HDZ_SANITIZE STREQUAL "address")
  # float-cast-overflow: a NaN or out-of-range double converted to an integer (a cell index from
  # a position gone bad) is undefined and not part of -fsanitize=undefined in GCC.
  set(hdz_san_flags -fsanitize=address,undefined,float-cast-overflow -fno-sanitize-recover=undefined,float-cast-overflow)
  target_compile_definitions(hdz_common INTERFACE _GLIBCXX_ASSERTIONS)
elseif(HDZ_SANITIZE STREQUAL "thread")
  set(hdz_san_flags -fsanitize=thread)
else()
  message(FATAL_ERROR "HDZ_SANITIZE='${HDZ_SANITIZE}': use address, thread or nothing")
endif()
list(APPEND hdz_san_flags -fno-omit-frame-pointer -g)
target_compile_options(hdz_common INTERFACE ${hdz_san_flags})
target_link_options(hdz_common INTERFACE ${hdz_san_flags})
target_compile_definitions(hdz_common INTERFACE HDZ_SANITIZE_${HDZ_SANITIZE})
# Executables only: a library's copy would never be linked (nothing refers to it).
target_sources(hdz_common INTERFACE
  "$<$<STREQUAL:$<TARGET_PROPERTY:TYPE>,EXECUTABLE>:${CMAKE_SOURCE_DIR}/cmake/sanitizer_defaults.cpp>")
message(STATUS "hdz: sanitizers ${HDZ_SANITIZE}: ${hdz_san_flags}")
