hdz_add_test_suite(test_coupling LIBS hdz::coupling
  SOURCES test_fluid_forces.cpp test_settling.cpp test_bed.cpp test_void_fraction.cpp test_coupled.cpp test_cfdem.cpp)
