# vsearch_visibility: the visibility map over (x, y, pan, tilt) (paper §II-C), its incremental
# update, the boundary voxels kept from map deltas, the reachable area on the visual plane,
# local maxima / clusters (§II-D) and their pictures. OpenCV (distance transform, connected
# components, PNG) stays private: only src/reachable.cpp and src/pictures.cpp include it.
vsearch_library(vsearch_visibility
  SOURCES src/visibility_map.cpp src/local_maxima.cpp src/boundary_tracker.cpp src/reachable.cpp
          src/pictures.cpp
  DEPS vsearch_core vsearch_world_model
  PRIVATE_DEPS vsearch_report opencv_core opencv_imgproc opencv_imgcodecs)
target_include_directories(vsearch_visibility SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
if(VSEARCH_BUILD_TESTS)
  file(GLOB VISIBILITY_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test/*_test.cpp)
  # The pictures test reads its PNGs back (OpenCV, as the library's own src/ does).
  vsearch_test(visibility_test LABEL unit SOURCES ${VISIBILITY_TESTS}
               DEPS vsearch_visibility opencv_core opencv_imgcodecs)
  target_include_directories(visibility_test SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
endif()
