add_executable(sim_plant main.cpp sim_plant_node.cpp)
target_link_libraries(sim_plant PRIVATE vsearch_sim vsearch_robot vsearch_bus vsearch_core)
vsearch_warnings(sim_plant)
