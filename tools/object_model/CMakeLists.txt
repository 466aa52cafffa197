# build/bin/vsearch_model: builds a planar object model from a photograph and prints a model file's
# summary. build/bin/vsearch_pose_bench: the pose measurements behind pose.hpp's default method
# and pose.cpp's likelihood constants (synthetic views of the box; prints, asserts nothing).
add_executable(vsearch_model model_main.cpp)
target_link_libraries(vsearch_model PRIVATE vsearch_recognition vsearch_core)
vsearch_warnings(vsearch_model)

add_executable(vsearch_pose_bench pose_bench.cpp)
target_link_libraries(vsearch_pose_bench PRIVATE vsearch_recognition opencv_core opencv_imgproc)
target_include_directories(vsearch_pose_bench PRIVATE ${CMAKE_SOURCE_DIR}/common/recognition/test)
target_include_directories(vsearch_pose_bench SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_compile_definitions(vsearch_pose_bench PRIVATE VSEARCH_DATA_DIR="${VSEARCH_DATA_DIR}")
vsearch_warnings(vsearch_pose_bench)

if(VSEARCH_BUILD_TESTS)
  vsearch_test(model_tool_test LABEL unit SOURCES test/model_tool_test.cpp DEPS vsearch_recognition)
  target_include_directories(model_tool_test PRIVATE ${CMAKE_SOURCE_DIR}/tools/test)
  add_dependencies(model_tool_test vsearch_model)
endif()
