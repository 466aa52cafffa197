# vsearch_navigation: navigation on the 2D projection of the map (paper §III-F, Fig. 5): the
# obstacles inflated for the walking footprint, the navigation function NF (wavefront of the 3-4
# Chamfer distance from the robot's cell), A* for the body and the motion cost MC (eq. 5).
# OpenCV (distance transform) stays private: only src/navigation.cpp includes it.
vsearch_library(vsearch_navigation
  SOURCES src/navigation.cpp
  DEPS vsearch_core vsearch_world_model
  PRIVATE_DEPS opencv_core opencv_imgproc)
target_include_directories(vsearch_navigation SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
if(VSEARCH_BUILD_TESTS)
  file(GLOB NAVIGATION_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test/*_test.cpp)
  vsearch_test(navigation_test LABEL unit SOURCES ${NAVIGATION_TESTS} DEPS vsearch_navigation)
endif()
