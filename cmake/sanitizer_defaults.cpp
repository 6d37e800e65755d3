// The sanitizer runtimes' defaults, compiled into every executable of a sanitizer build
// (cmake/sanitizers.cmake, docs/sanitizers.md), so that ctest, a test run by hand and a child
// process started by a test all run under the same settings. ASAN_OPTIONS, UBSAN_OPTIONS,
// LSAN_OPTIONS and TSAN_OPTIONS in the environment still override them.
#define HDZ_SANITIZER_HOOK extern "C" __attribute__((visibility("default"), used)) const char*

#if defined(HDZ_SANITIZE_address)
// check_initialization_order: a static initialiser reading another file's global before it is
// built is reported, not silently read as zero.
HDZ_SANITIZER_HOOK __asan_default_options() { return "check_initialization_order=1:detect_leaks=1"; }
// Every finding stops the program with a stack (the build also has -fno-sanitize-recover).
HDZ_SANITIZER_HOOK __ubsan_default_options() { return "print_stacktrace=1:halt_on_error=1"; }
// No leak suppressions: the one source of leaks outside hdz, Open MPI's start-up, is left out
// of the check where the driver calls MPI_Init (drivers/hdz_main.cpp).
#endif

#if defined(HDZ_SANITIZE_thread)
// halt_on_error: the first race fails the test (a report alone would pass it).
HDZ_SANITIZER_HOOK __tsan_default_options() { return "halt_on_error=1:second_deadlock_stack=1"; }
#endif
