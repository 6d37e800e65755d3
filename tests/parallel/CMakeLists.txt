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
