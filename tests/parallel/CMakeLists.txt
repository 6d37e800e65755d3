# The decomposed DEM and fluid on 1, 2 and 3 ranks (mpirun --oversubscribe: the CI machine has two cores).
add_executable(test_parallel test_mpi_dem.cpp test_mpi_fluid.cpp test_main_mpi.cpp)
target_link_libraries(test_parallel PRIVATE hdz::parallel hdz::dem hdz::cfd hdz::analysis GTest::gtest hdz_warnings)
set_target_properties(test_parallel PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
foreach(np 1 2 3)
  add_test(NAME parallel.dem.np${np}
           COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} ${np} --oversubscribe --bind-to none
                   ${MPIEXEC_PREFLAGS} $<TARGET_FILE:test_parallel> ${MPIEXEC_POSTFLAGS})
  # Root in containers; one thread per rank (the ranks share the two cores).
  set_tests_properties(parallel.dem.np${np} PROPERTIES LABELS test_parallel TIMEOUT 600
                       ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMP_NUM_THREADS=1;OMP_PROC_BIND=false")
endforeach()

# hdz run under mpirun, driven as a user runs it (each test starts mpirun itself).
hdz_add_test_suite(test_run_on_ranks LIBS hdz::io SOURCES test_run_on_ranks.cpp)
target_compile_definitions(test_run_on_ranks PRIVATE HDZ_DRIVER_PATH="$<TARGET_FILE:hdz_driver>"
                                                     HDZ_MPIEXEC="${MPIEXEC_EXECUTABLE}")
add_dependencies(test_run_on_ranks hdz_driver)
