# vsearch_recognition: object recognition (paper §II-B, §III-H): object models (SIFT features
# with their positions in the object's frame, Rmin / Rmax from the features' scales) and their
# detection in an image with RANSAC. OpenCV stays private to src/.
vsearch_library(vsearch_recognition
  SOURCES src/object_model.cpp src/detect.cpp
  DEPS vsearch_core Eigen3::Eigen
  PRIVATE_DEPS opencv_core opencv_imgproc opencv_imgcodecs opencv_features2d opencv_calib3d)
target_include_directories(vsearch_recognition SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
if(VSEARCH_BUILD_TESTS)
  file(GLOB RECOGNITION_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test/*_test.cpp)
  if(RECOGNITION_TESTS)
    vsearch_test(recognition_test LABEL unit SOURCES ${RECOGNITION_TESTS} DEPS vsearch_recognition)
  endif()
endif()
