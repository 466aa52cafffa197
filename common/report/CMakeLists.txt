# vsearch_report: the mission report's pictures (top view of the final map with the path and each
# view's frustum; unknown % and distance against views; heat maps such as the target probability,
# with a colour bar). OpenCV stays private to src/.
vsearch_library(vsearch_report
  SOURCES src/pictures.cpp src/canvas.cpp src/heat_map.cpp
  DEPS vsearch_core vsearch_world_model
  PRIVATE_DEPS opencv_core opencv_imgproc opencv_imgcodecs)
target_include_directories(vsearch_report SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
if(VSEARCH_BUILD_TESTS)
  file(GLOB REPORT_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test/*_test.cpp)
  if(REPORT_TESTS)
    vsearch_test(report_test LABEL unit SOURCES ${REPORT_TESTS} DEPS vsearch_report opencv_core opencv_imgcodecs)
    target_include_directories(report_test SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
  endif()
endif()
