add_executable(sim_plant main.cpp sim_plant_node.cpp)
target_link_libraries(sim_plant PRIVATE vsearch_sim vsearch_bus vsearch_core)
target_compile_definitions(sim_plant PRIVATE VSEARCH_DEPLOY_DIR="${VSEARCH_DEPLOY_DIR}")
vsearch_warnings(sim_plant)
