# Fuzz targets (issue 14): the decoding and validation of every IDL type a service reads
# (fuzz_idl), the .bt / .ot loaders (fuzz_map_file), the MCAP reader (fuzz_mcap), the JSON of
# robot descriptions, scenes and configs (fuzz_json). Each is a LLVMFuzzerTestOneInput:
# - in every build, fuzz_<target>_corpus runs it on its seed corpus (tests/fuzz/corpus/<target>,
#   where every crash found and fixed is kept), a test in the suite;
# - with VSEARCH_FUZZ=ON (clang, tools/fuzz/run.sh builds build-fuzz so) it is a libFuzzer binary
#   bin/<target> with ASan and UBSan, run for 5 s each by the test fuzz_bounded (in the suite;
#   tools/run.sh test builds build-fuzz first) or for as long as one likes by hand.
set(VSEARCH_FUZZ_TARGETS fuzz_idl fuzz_map_file fuzz_mcap fuzz_json)
set(fuzz_idl_DEPS vsearch_bus)
set(fuzz_map_file_DEPS vsearch_world_model)
set(fuzz_mcap_DEPS vsearch_record_mcap)
set(fuzz_json_DEPS vsearch_sim vsearch_core)
foreach(t ${VSEARCH_FUZZ_TARGETS})
  if(VSEARCH_FUZZ)
    set(exe ${t})
    add_executable(${exe} ${t}.cpp)
    target_compile_options(${exe} PRIVATE -fsanitize=fuzzer)
    target_link_options(${exe} PRIVATE -fsanitize=fuzzer)
  else()
    set(exe ${t}_replay)
    add_executable(${exe} ${t}.cpp replay_main.cpp)
    add_test(NAME ${t}_corpus COMMAND ${exe} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${t})
    set_tests_properties(${t}_corpus PROPERTIES LABELS unit TIMEOUT 60)
  endif()
  target_link_libraries(${exe} PRIVATE ${${t}_DEPS})
endforeach()
if(NOT VSEARCH_FUZZ)
  # The bounded libFuzzer run (5 s a target, from the seeds; builds build-fuzz if it is not there).
  add_test(NAME fuzz_bounded COMMAND ${CMAKE_SOURCE_DIR}/tools/fuzz/run.sh 5)
  set_tests_properties(fuzz_bounded PROPERTIES LABELS unit TIMEOUT 600 RUN_SERIAL TRUE)
  add_executable(fuzz_make_seeds make_seeds.cpp)
  target_link_libraries(fuzz_make_seeds PRIVATE vsearch_bus vsearch_record vsearch_world_model)
endif()
