# vsearch_visibility: the visibility map over (x, y, pan, tilt) (paper §II-C), its incremental
# update, the reachable area on the visual plane, and local maxima / clusters (§II-D).
# OpenCV (distance transform, flood fill, PNG) stays private to src/reachable.cpp and src/pictures.cpp.
vsearch_library(vsearch_visibility
  SOURCES src/visibility_map.cpp
  DEPS vsearch_core)
if(VSEARCH_BUILD_TESTS)
  file(GLOB VISIBILITY_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test/*_test.cpp)
  vsearch_test(visibility_test LABEL unit SOURCES ${VISIBILITY_TESTS} DEPS vsearch_visibility)
endif()
