# libFuzzer harnesses for the scene parser and the grain-file readers (HDZ_FUZZ=ON, Clang only:
# configure a separate build with CMAKE_CXX_COMPILER=clang++ and build the targets hdz_fuzz_scene
# and hdz_fuzz_grains). The io sources are compiled again here with the fuzzer's coverage and
# AddressSanitizer + UBSan, so the harnesses do not link the uninstrumented hdz_io.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "HDZ_FUZZ=ON needs Clang (libFuzzer); this build uses ${CMAKE_CXX_COMPILER_ID}")
endif()
set(hdz_fuzz_flags -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined -g -O1)
set(io ${CMAKE_SOURCE_DIR}/src/io)
set(hdz_fuzz_scene_sources ${io}/scene.cpp ${io}/scene_schema.cpp)
set(hdz_fuzz_grain_sources ${io}/grain_import.cpp ${io}/grain_columns.cpp ${io}/grain_tokenizer.cpp
                           ${io}/grain_validation.cpp ${io}/grain_reader_csv.cpp
                           ${io}/grain_reader_lammps_data.cpp ${io}/grain_reader_lammps_dump.cpp)
add_executable(hdz_fuzz_scene fuzz_scene.cpp ${hdz_fuzz_scene_sources})
add_executable(hdz_fuzz_grains fuzz_grains.cpp ${hdz_fuzz_grain_sources})
foreach(t hdz_fuzz_scene hdz_fuzz_grains)
  target_link_libraries(${t} PRIVATE hdz_common hdz_warnings)
  # libstdc++'s checks: an empty std::optional dereferenced or a vector indexed past its end
  # reads memory the object owns, which AddressSanitizer cannot see.
  target_compile_definitions(${t} PRIVATE _GLIBCXX_ASSERTIONS)
  target_compile_options(${t} PRIVATE ${hdz_fuzz_flags})
  target_link_options(${t} PRIVATE ${hdz_fuzz_flags})
  set_target_properties(${t} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
endforeach()
