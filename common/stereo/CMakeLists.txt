# vsearch_stereo: depth from the stereo head's rectified pair (issue 18): OpenCV's StereoSGBM (and
# StereoBM, the plain baseline), an ORB check that the pair is rectified, the disparity as a cloud
# with the map server's validity rules, 16-bit disparity PNGs. OpenCV stays private to src/.
vsearch_library(vsearch_stereo
  SOURCES src/stereo.cpp
  DEPS vsearch_core Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE_DEPS opencv_core opencv_imgproc opencv_imgcodecs opencv_features2d opencv_calib3d)
target_include_directories(vsearch_stereo SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
if(VSEARCH_BUILD_TESTS)
  # Pairs rendered by the simulator's image camera, against its own depth.
  vsearch_test(stereo_test LABEL unit SOURCES test/stereo_test.cpp DEPS vsearch_stereo vsearch_sim)
endif()
