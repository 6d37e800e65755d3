# hdz: coupled CFD-DEM solver for debris flows against a barrier, with in-situ dead-zone analysis.
cmake_minimum_required(VERSION 3.16)
project(hdz VERSION 0.1.0 LANGUAGES C CXX)  # C is needed by FindHDF5

option(HDZ_ENABLE_MPI "Initialise MPI in the driver (Open MPI)" ON)
option(HDZ_ENABLE_TESTS "Build the GoogleTest suite" ON)
option(HDZ_ENABLE_BENCHMARKS "Build the Google Benchmark programs" ON)
option(HDZ_NATIVE "Compile with -march=native" OFF)
option(HDZ_STRICT "A test suite with a missing source is an error (off: skipped with a warning)" ON)
option(HDZ_FUZZ "Build the libFuzzer harnesses of tests/fuzz (Clang only)" OFF)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

include(FeatureSummary)

find_package(Kokkos 3.4 CONFIG REQUIRED)
find_package(Eigen3 3.3 CONFIG REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(tomlplusplus CONFIG QUIET)
if(NOT tomlplusplus_FOUND)
  find_path(TOMLPP_INCLUDE_DIR toml++/toml.h REQUIRED)
endif()
find_package(CLI11 CONFIG REQUIRED)
if(HDZ_ENABLE_MPI)
  find_package(MPI REQUIRED COMPONENTS CXX)
endif()
find_package(Threads REQUIRED)

set_package_properties(Kokkos PROPERTIES TYPE REQUIRED PURPOSE "performance-portable kernels")
set_package_properties(Eigen3 PROPERTIES TYPE REQUIRED PURPOSE "small dense linear algebra: fits, fabric tensor")
set_package_properties(HDF5 PROPERTIES TYPE REQUIRED PURPOSE "run output and checkpoints")
set_package_properties(CLI11 PROPERTIES TYPE REQUIRED PURPOSE "driver command line")

if(Kokkos_ENABLE_CUDA)
  set(HDZ_BACKEND "cuda")
elseif(Kokkos_ENABLE_OPENMP)
  set(HDZ_BACKEND "openmp")
else()
  set(HDZ_BACKEND "serial")
  message(WARNING "hdz: this Kokkos has neither OpenMP nor CUDA; kernels run serially")
endif()

# The source version is taken at build time, not at configure time (cmake/git_version.cmake).
set(HDZ_GIT_VERSION_CPP ${CMAKE_BINARY_DIR}/generated/git_version.cpp)
execute_process(COMMAND ${CMAKE_COMMAND} -DSRC=${CMAKE_SOURCE_DIR} -DOUT=${HDZ_GIT_VERSION_CPP}
                -P ${CMAKE_SOURCE_DIR}/cmake/git_version.cmake)
add_custom_target(hdz_git_version
                  COMMAND ${CMAKE_COMMAND} -DSRC=${CMAKE_SOURCE_DIR} -DOUT=${HDZ_GIT_VERSION_CPP}
                          -P ${CMAKE_SOURCE_DIR}/cmake/git_version.cmake
                  BYPRODUCTS ${HDZ_GIT_VERSION_CPP} VERBATIM)
configure_file(cmake/config.hpp.in ${CMAKE_BINARY_DIR}/include/hdz/config.hpp @ONLY)

add_library(hdz_warnings INTERFACE)
if(NOT Kokkos_ENABLE_CUDA)
  target_compile_options(hdz_warnings INTERFACE -Wall -Wextra)
endif()
if(HDZ_NATIVE)
  target_compile_options(hdz_warnings INTERFACE -march=native)
endif()

# The library, one target per component so that each can be built and tested alone:
# containers and services in src/<component>/, device kernels (header-only) in kernels/.
# hdz::core is all of them together.
add_library(hdz_common INTERFACE)
target_include_directories(hdz_common INTERFACE ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR}/include)
target_link_libraries(hdz_common INTERFACE Kokkos::kokkos Eigen3::Eigen HDF5::HDF5 Threads::Threads)
if(tomlplusplus_FOUND)
  target_link_libraries(hdz_common INTERFACE tomlplusplus::tomlplusplus)
else()
  target_include_directories(hdz_common SYSTEM INTERFACE ${TOMLPP_INCLUDE_DIR})
endif()
if(HDZ_ENABLE_MPI)
  target_link_libraries(hdz_common INTERFACE MPI::MPI_CXX)
endif()
include(cmake/sanitizers.cmake)  # HDZ_SANITIZE=address|thread

function(hdz_component name)  # hdz_component(name DEPENDS other...)
  cmake_parse_arguments(C "" "" "DEPENDS" ${ARGN})
  file(GLOB_RECURSE srcs CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/${name}/*.cpp)
  set(deps hdz_common)
  foreach(d ${C_DEPENDS})
    list(APPEND deps hdz_${d})
  endforeach()
  if(srcs)
    add_library(hdz_${name} ${srcs})
    target_link_libraries(hdz_${name} PUBLIC ${deps} PRIVATE hdz_warnings)
  else()
    add_library(hdz_${name} INTERFACE)
    target_link_libraries(hdz_${name} INTERFACE ${deps})
  endif()
  add_library(hdz::${name} ALIAS hdz_${name})
endfunction()

hdz_component(core_base)
hdz_component(io DEPENDS core_base)
# The default scene is embedded in the library, so "hdz run" needs no file; so is the reduced wet
# M, for the tools that want a wet channel without a file.
set(HDZ_DEFAULT_SCENE_FILE ${CMAKE_SOURCE_DIR}/inputs/demo_dry.toml)
set(HDZ_WET_DEMO_SCENE_FILE ${CMAKE_SOURCE_DIR}/inputs/demo.toml)
file(READ ${HDZ_DEFAULT_SCENE_FILE} HDZ_DEFAULT_SCENE)
file(READ ${HDZ_WET_DEMO_SCENE_FILE} HDZ_WET_DEMO_SCENE)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${HDZ_DEFAULT_SCENE_FILE} ${HDZ_WET_DEMO_SCENE_FILE})
configure_file(cmake/default_scene.cpp.in ${CMAKE_BINARY_DIR}/generated/default_scene.cpp @ONLY)
target_sources(hdz_io PRIVATE ${CMAKE_BINARY_DIR}/generated/default_scene.cpp)
hdz_component(dem DEPENDS core_base io)
hdz_component(analysis DEPENDS core_base io dem)
hdz_component(cfd DEPENDS core_base io)
hdz_component(coupling DEPENDS dem cfd)
hdz_component(run DEPENDS io dem analysis cfd coupling)
if(HDZ_ENABLE_MPI)
  hdz_component(parallel DEPENDS dem cfd)  # the domain decomposition over MPI ranks
endif()
target_sources(hdz_run PRIVATE ${HDZ_GIT_VERSION_CPP})
add_dependencies(hdz_run hdz_git_version)
set_source_files_properties(${HDZ_GIT_VERSION_CPP} PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
if(Kokkos_ENABLE_CUDA)
  # Sources that include no Kokkos header are compiled by the host compiler alone (nvcc_wrapper's
  # --host-only): toml++ does not compile under nvcc 11.8 (the scene parser has no kernels), and
  # through nvcc each of the others cost 6-17 s of CPU for device passes that find nothing.
  # Should one of them come to include Kokkos, Kokkos stops its compilation with an #error.
  set(HDZ_HOST_ONLY_SOURCES src/io/scene.cpp src/io/scene_schema.cpp src/io/h5file.cpp
                            src/run/task_graph.cpp)
  list(TRANSFORM HDZ_HOST_ONLY_SOURCES PREPEND ${CMAKE_SOURCE_DIR}/)
  set_source_files_properties(${HDZ_HOST_ONLY_SOURCES} ${CMAKE_BINARY_DIR}/generated/default_scene.cpp
                              ${HDZ_GIT_VERSION_CPP} PROPERTIES COMPILE_OPTIONS --host-only)
  # ./hdz builds CUDA as unity files (CMAKE_UNITY_BUILD, docs/gpu.md). A source that defines a
  # name with internal linkage which another source of its target defines too stays out.
  set_source_files_properties(${CMAKE_SOURCE_DIR}/src/analysis/postprocess.cpp  # pi
                              PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
endif()
add_library(hdz_core INTERFACE)
target_link_libraries(hdz_core INTERFACE hdz_run)
add_library(hdz::core ALIAS hdz_core)

add_subdirectory(drivers)

if(HDZ_ENABLE_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
  if(Kokkos_ENABLE_CUDA AND NOT CMAKE_VERSION VERSION_LESS 3.18)
    # The same for the tests: host-only sources (test_main.cpp includes Kokkos and goes through
    # nvcc), and sources kept out of the unity files (the clashing names in the comment).
    function(hdz_cuda_test_sources component property)
      set(d ${CMAKE_SOURCE_DIR}/tests/${component})
      if(EXISTS ${d}/CMakeLists.txt AND NOT component IN_LIST HDZ_SKIP_TESTS)
        set(files ${ARGN})
        list(TRANSFORM files PREPEND ${d}/)
        set_source_files_properties(${files} DIRECTORY ${d} PROPERTIES ${property})
      endif()
    endfunction()
    # (test_scene.cpp resolves scenes into the solvers' parameter structs, which include Kokkos.)
    hdz_cuda_test_sources(core "COMPILE_OPTIONS;--host-only" test_h5file.cpp test_task_graph.cpp)
    hdz_cuda_test_sources(dem "SKIP_UNITY_BUILD_INCLUSION;ON" test_impacts.cpp)        # Sphere, make_grains
    hdz_cuda_test_sources(coupling "SKIP_UNITY_BUILD_INCLUSION;ON" test_settling.cpp test_cfdem.cpp)  # g0
    # Files with helpers of their own in anonymous namespaces, kept out of the unity files whole.
    hdz_cuda_test_sources(run "SKIP_UNITY_BUILD_INCLUSION;ON" test_blowup.cpp)
    hdz_cuda_test_sources(cfd "SKIP_UNITY_BUILD_INCLUSION;ON" test_slump.cpp)
    hdz_cuda_test_sources(analysis "SKIP_UNITY_BUILD_INCLUSION;ON" test_front.cpp)
  endif()
endif()
if(HDZ_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
if(HDZ_ENABLE_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_subdirectory(perf)
endif()

feature_summary(WHAT ALL)
message(STATUS "hdz ${PROJECT_VERSION}: backend ${HDZ_BACKEND}, "
               "MPI ${HDZ_ENABLE_MPI}, build ${CMAKE_BUILD_TYPE}")
