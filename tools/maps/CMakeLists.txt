# build/bin/vsearch_maps: writes test maps as OctoMap binary trees: hard variants of a real scan
# (shifted, tilted, stray returns, uneven floor, emptied region), a large synthetic outdoor map,
# and a map's facts (map_tool.cpp). vsearch_map_making: the functions behind it, which the test
# calls directly (map_making.hpp; OctoMap only in map_making.cpp and the test).
add_library(vsearch_map_making STATIC map_making.cpp)
target_include_directories(vsearch_map_making PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_include_directories(vsearch_map_making SYSTEM PUBLIC ${OCTOMAP_INCLUDE_DIRS})
target_link_libraries(vsearch_map_making PUBLIC ${OCTOMAP_LIBRARIES})
vsearch_warnings(vsearch_map_making)

add_executable(vsearch_maps map_tool.cpp)
target_link_libraries(vsearch_maps PRIVATE vsearch_map_making vsearch_core)
set_target_properties(vsearch_maps PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
vsearch_warnings(vsearch_maps)

if(VSEARCH_BUILD_TESTS)
  vsearch_test(map_tool_test LABEL unit SOURCES test/map_tool_test.cpp DEPS vsearch_map_making)
  target_include_directories(map_tool_test PRIVATE ${CMAKE_SOURCE_DIR}/tools/test)
  target_compile_definitions(map_tool_test PRIVATE VSEARCH_MAPS_BIN="$<TARGET_FILE:vsearch_maps>")
  add_dependencies(map_tool_test vsearch_maps)
endif()
