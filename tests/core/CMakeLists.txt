hdz_add_test_suite(test_core LIBS hdz::run SOURCES test_scene.cpp test_h5file.cpp test_task_graph.cpp
                    test_cell_list.cpp)
# The scene test reads every scene under inputs/.
target_compile_definitions(test_core PRIVATE HDZ_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
