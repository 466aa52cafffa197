# vsearch_recognition: object recognition (paper §II-B, §III-H): object models (SIFT features
# with their positions in the object's frame, Rmin / Rmax from the features' scales) and their
# detection in an image with RANSAC, and the object's pose from a view with depth (PCL's
# sample-consensus registration or OpenCV's PnP). OpenCV and PCL stay private to src/ (PCL's
# headers only in src/pose.cpp).
vsearch_library(vsearch_recognition
  SOURCES src/object_model.cpp src/detect.cpp src/pose.cpp
  DEPS vsearch_core Eigen3::Eigen
  PRIVATE_DEPS opencv_core opencv_imgproc opencv_imgcodecs opencv_features2d opencv_calib3d
               pcl_sample_consensus pcl_common)
target_include_directories(vsearch_recognition SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
if(VSEARCH_BUILD_TESTS)
  file(GLOB RECOGNITION_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test/*_test.cpp)
  if(RECOGNITION_TESTS)
    # The pose tests render synthetic views with OpenCV (test/synthetic_view.hpp).
    vsearch_test(recognition_test LABEL unit SOURCES ${RECOGNITION_TESTS}
                 DEPS vsearch_recognition opencv_core opencv_imgproc)
    target_include_directories(recognition_test SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
  endif()
endif()
