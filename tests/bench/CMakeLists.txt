# build/bench/vsearch_bench: Google Benchmark, each benchmark beside its baseline in one run.
# Not a test: the test command does not run it.
#   build/bench/vsearch_bench --benchmark_min_time=0.5
# Add a benchmark file: append it to VSEARCH_BENCH_SOURCES and its library to VSEARCH_BENCH_DEPS.
find_package(benchmark REQUIRED)

set(VSEARCH_BENCH_SOURCES
  lab_look_around.cpp
  map_benchmarks.cpp
  visibility_benchmarks.cpp
  decision_benchmarks.cpp
  navigation_benchmarks.cpp
  rating_benchmarks.cpp
  record_benchmarks.cpp
  stereo_benchmarks.cpp
)
set(VSEARCH_BENCH_DEPS
  vsearch_stereo
  vsearch_record
  vsearch_visibility
  vsearch_navigation
  vsearch_bus
  vsearch_process
  vsearch_rating
  vsearch_world_model
  vsearch_sim
  vsearch_core
)

add_executable(vsearch_bench ${VSEARCH_BENCH_SOURCES})
target_link_libraries(vsearch_bench PRIVATE ${VSEARCH_BENCH_DEPS}
  benchmark::benchmark benchmark::benchmark_main Threads::Threads)
target_compile_definitions(vsearch_bench PRIVATE
  VSEARCH_DEPLOY_DIR="${VSEARCH_DEPLOY_DIR}" VSEARCH_DATA_DIR="${VSEARCH_DATA_DIR}"
  VSEARCH_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
# BM_Decision runs the services as processes.
add_dependencies(vsearch_bench map_server sim_plant visibility_map planner rating_worker)
set_target_properties(vsearch_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bench)
vsearch_warnings(vsearch_bench)
