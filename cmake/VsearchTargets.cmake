# Helpers that give every project target the same warnings and layout.
#   vsearch_library(NAME SOURCES ... DEPS ...)   static library with include/ as its public headers
#   vsearch_warnings(TARGET)                      -Wall -Wextra -Werror (never on generated code)
#   vsearch_test(NAME LABEL label SOURCES ... DEPS ...)  GoogleTest executable registered with CTest
function(vsearch_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Werror)
endfunction()

function(vsearch_library name)
  cmake_parse_arguments(A "" "" "SOURCES;DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(${name} STATIC ${A_SOURCES})
  target_include_directories(${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(${name} PUBLIC ${A_DEPS} PRIVATE ${A_PRIVATE_DEPS})
  set_target_properties(${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  vsearch_warnings(${name})
endfunction()

function(vsearch_test name)
  cmake_parse_arguments(A "" "LABEL;TIMEOUT" "SOURCES;DEPS" ${ARGN})
  if(NOT A_LABEL)
    set(A_LABEL unit)
  endif()
  if(NOT A_TIMEOUT)
    set(A_TIMEOUT 120)
  endif()
  add_executable(${name} ${A_SOURCES})
  target_link_libraries(${name} PRIVATE ${A_DEPS} GTest::gtest GTest::gtest_main Threads::Threads)
  target_compile_definitions(${name} PRIVATE
    VSEARCH_DEPLOY_DIR="${VSEARCH_DEPLOY_DIR}" VSEARCH_DATA_DIR="${VSEARCH_DATA_DIR}"
    VSEARCH_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  vsearch_warnings(${name})
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES LABELS ${A_LABEL} TIMEOUT ${A_TIMEOUT})
  if(VSEARCH_SANITIZE)
    # Debian's libfastrtps 2.9.1 itself deletes an RTPSWriter member with a mismatched size
    # (~RTPSWriter, inside the library): not our code, so that one ASan check is off; the
    # services the tests start inherit the setting.
    set_tests_properties(${name} PROPERTIES ENVIRONMENT "ASAN_OPTIONS=new_delete_type_mismatch=0")
  endif()
endfunction()
