# One executable per service, a thin main over a node that wires topics to library calls.
foreach(svc sim_plant map_server visibility_map rating_worker planner)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${svc}/CMakeLists.txt)
    add_subdirectory(${svc})
  endif()
endforeach()
