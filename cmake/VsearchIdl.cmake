# vsearch_idl_generate(TARGET name IDL_FILES a.idl b.idl ...)
# Runs fastddsgen once over all IDL files (one rule, so parallel make never races on a file that
# two rules would write) into the build tree and builds the generated code as a static library.
# -replace: without it fastddsgen silently keeps stale files; -cs: fields named like their types.
# Warnings-as-errors do not apply here; the two warnings fastddsgen's code trips are silenced.
find_program(FASTDDSGEN fastddsgen REQUIRED)

function(vsearch_idl_generate)
  cmake_parse_arguments(A "" "TARGET" "IDL_FILES" ${ARGN})
  set(out_dir ${CMAKE_CURRENT_BINARY_DIR}/generated/vsearch/msg)
  set(outputs "")
  foreach(idl ${A_IDL_FILES})
    get_filename_component(base ${idl} NAME_WE)
    list(APPEND outputs ${out_dir}/${base}.cxx ${out_dir}/${base}PubSubTypes.cxx)
  endforeach()
  add_custom_command(
    OUTPUT ${outputs}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${out_dir}
    COMMAND ${FASTDDSGEN} -replace -cs -d ${out_dir} ${A_IDL_FILES}
    DEPENDS ${A_IDL_FILES}
    WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}
    COMMENT "fastddsgen: generating DDS types from idl/"
    VERBATIM)
  add_library(${A_TARGET} STATIC ${outputs})
  target_include_directories(${A_TARGET} SYSTEM PUBLIC ${CMAKE_CURRENT_BINARY_DIR}/generated)
  target_link_libraries(${A_TARGET} PUBLIC fastcdr fastrtps)
  target_compile_options(${A_TARGET} PRIVATE -w)
  set_target_properties(${A_TARGET} PROPERTIES POSITION_INDEPENDENT_CODE ON)
endfunction()
