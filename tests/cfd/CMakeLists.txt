# Fluid solver tests: every tests/cfd/test_*.cpp.
file(GLOB HDZ_CFD_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
hdz_add_test_suite(test_cfd LIBS hdz::cfd SOURCES ${HDZ_CFD_TESTS})
