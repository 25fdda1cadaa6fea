# handeye_check_test(NAME name SOURCES ... LIBS ... [LABELS ...] [TIMEOUT s])
# Builds a Check runner and registers it with CTest. Its main() is test/lib/check_main.c: the
# runner's sources define he_check_suites() (test/lib/check_main.h). CK_ENV keeps Check's
# closing summary plain.
function(handeye_check_test)
  cmake_parse_arguments(T "" "NAME;TIMEOUT" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${T_NAME} ${T_SOURCES} ${CMAKE_SOURCE_DIR}/test/lib/check_main.c)
  target_include_directories(${T_NAME} PRIVATE ${CMAKE_SOURCE_DIR}/test/lib)
  target_compile_options(${T_NAME} PRIVATE ${HANDEYE_WARN})
  target_link_libraries(${T_NAME} PRIVATE ${T_LIBS} PkgConfig::CHECK)
  set_target_properties(${T_NAME} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/test)
  add_test(NAME ${T_NAME} COMMAND ${T_NAME} WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 300)
  endif()
  set(labels unit ${T_LABELS})
  if(HANDEYE_ASAN)
    list(APPEND labels asan)
  endif()
  set_tests_properties(${T_NAME} PROPERTIES TIMEOUT ${T_TIMEOUT} LABELS "${labels}"
    ENVIRONMENT "CK_VERBOSITY=normal;HANDEYE_ROOT=${CMAKE_SOURCE_DIR};HANDEYE_BUILD=${CMAKE_BINARY_DIR}")
  handeye_serial_if_realtime(${T_NAME} "${labels}")
endfunction()

# Integration tests run real processes against the wall clock (20/10 Hz, dead-man bounds): on a
# machine of two cores, a CPU-heavy unit test beside them (test_libvs under ASan) stretched their
# cycles until a timing bound failed. CTest runs each of them alone (RUN_SERIAL); unit tests
# still run in parallel with each other.
# -DHANDEYE_SERIAL_REALTIME=OFF lets them run in parallel (each has a port of its own) on a
# machine with the cores to spare.
option(HANDEYE_SERIAL_REALTIME "run the integration tests one at a time" ON)
function(handeye_serial_if_realtime name labels)
  if(HANDEYE_SERIAL_REALTIME AND "integration" IN_LIST labels)
    set_tests_properties(${name} PROPERTIES RUN_SERIAL TRUE)
  endif()
endfunction()

# handeye_py_test(name "labels" timeout): registers the Python test script
# ${CMAKE_CURRENT_SOURCE_DIR}/<name>.py, run by the tools' venv from the source tree, with
# tools/ and the shared test helpers (test/lib) on its path.
function(handeye_py_test name labels timeout)
  add_test(NAME ${name} COMMAND ${CMAKE_SOURCE_DIR}/.venv/bin/python ${CMAKE_CURRENT_SOURCE_DIR}/${name}.py
           WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
  set_tests_properties(${name} PROPERTIES TIMEOUT ${timeout} LABELS "${labels}"
    ENVIRONMENT "HANDEYE_ROOT=${CMAKE_SOURCE_DIR};HANDEYE_BUILD=${CMAKE_BINARY_DIR};PYTHONPATH=${CMAKE_SOURCE_DIR}/tools:${CMAKE_SOURCE_DIR}/test/lib;PYTHONDONTWRITEBYTECODE=1")
  handeye_serial_if_realtime(${name} "${labels}")
endfunction()
