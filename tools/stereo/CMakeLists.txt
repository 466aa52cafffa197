# build/bin/vsearch_stereo: the stereo library on two image files (a user tuning a real rig): the
# disparity as a 16-bit PNG in 1/16 pixel, the points as a PCD file (PCL's writer: libpcl_io
# linked directly, as PCL's CMake component pulls VTK's, whose MPI target Debian 12 lacks).
# build/bin/vsearch_stereo_pair: the simulator's pair of one view with its true depth.
find_library(VSEARCH_PCL_IO pcl_io REQUIRED)
add_executable(vsearch_stereo_tool stereo_tool.cpp)
target_link_libraries(vsearch_stereo_tool PRIVATE vsearch_stereo vsearch_core ${VSEARCH_PCL_IO} ${PCL_COMMON_LIBRARIES})
target_include_directories(vsearch_stereo_tool SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
set_target_properties(vsearch_stereo_tool PROPERTIES OUTPUT_NAME vsearch_stereo RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
vsearch_warnings(vsearch_stereo_tool)

add_executable(vsearch_stereo_pair stereo_pair.cpp)
target_link_libraries(vsearch_stereo_pair PRIVATE vsearch_stereo vsearch_sim vsearch_core nlohmann_json::nlohmann_json)
set_target_properties(vsearch_stereo_pair PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
vsearch_warnings(vsearch_stereo_pair)

if(VSEARCH_BUILD_TESTS)
  add_test(NAME stereo_tool_test COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/stereo_tool_test.sh ${CMAKE_BINARY_DIR}/bin
                                         ${VSEARCH_DEPLOY_DIR})
  set_tests_properties(stereo_tool_test PROPERTIES LABELS unit TIMEOUT 120)
endif()
