# The vsearch launcher (build/bin/vsearch) and developer tools.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/vsearch/CMakeLists.txt)
  add_subdirectory(vsearch)
endif()
