add_executable(stereo main.cpp stereo_node.cpp)
target_link_libraries(stereo PRIVATE vsearch_stereo vsearch_bus vsearch_core)
vsearch_warnings(stereo)
