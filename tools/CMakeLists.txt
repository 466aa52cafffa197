# The vsearch launcher (build/bin/vsearch) and developer tools.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/vsearch/CMakeLists.txt)
  add_subdirectory(vsearch)
endif()
add_subdirectory(object_model)
add_subdirectory(maps)
add_subdirectory(stereo)
# The measurement of the recognizer's range on rendered views (tools/experiments/detector_range.cpp).
add_executable(detector_range experiments/detector_range.cpp)
target_link_libraries(detector_range PRIVATE vsearch_sim vsearch_recognition vsearch_core nlohmann_json::nlohmann_json)
target_compile_definitions(detector_range PRIVATE VSEARCH_DATA_DIR="${VSEARCH_DATA_DIR}")
set_target_properties(detector_range PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
vsearch_warnings(detector_range)
# The deployment's DDS security material (tools/security/make_pki.sh) and its test.
if(VSEARCH_BUILD_TESTS)
  add_test(NAME pki_test COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/security/pki_test.sh)
  set_tests_properties(pki_test PROPERTIES LABELS unit TIMEOUT 60)
endif()
