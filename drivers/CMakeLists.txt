add_executable(hdz_driver hdz_main.cpp)
set_target_properties(hdz_driver PROPERTIES OUTPUT_NAME hdz RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
target_link_libraries(hdz_driver PRIVATE hdz::core CLI11::CLI11 hdz_warnings)
if(HDZ_ENABLE_MPI)
  target_link_libraries(hdz_driver PRIVATE hdz::parallel)  # mpirun -np N hdz run: the DEM over ranks
endif()
