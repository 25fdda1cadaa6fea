# common/ (libhecommon, hegeom): config, channels, camera config, command line and the geometry
# core (test_common, suite geom); message
# validation (test_validate, and test_stereo_view for the in-place image decoder, both also under
# the sanitizer build); lcm-spy headless and the
# network-namespace helper (integration); the decode + validate bench and the bench runner.
handeye_check_test(NAME test_common SOURCES test_common.c test_geom.c LIBS hecommon vs)
target_include_directories(test_common PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
handeye_check_test(NAME test_loop SOURCES test_loop.c LIBS hecommon)
handeye_check_test(NAME test_validate SOURCES test_validate.c LIBS hecommon TIMEOUT 120)
# The decoders' allocations are measured through a malloc wrapper (see test_validate.c).
target_link_options(test_validate PRIVATE -Wl,--wrap=malloc)
handeye_check_test(NAME test_stereo_view SOURCES test_stereo_view.c LIBS hecommon TIMEOUT 120)
target_link_options(test_stereo_view PRIVATE -Wl,--wrap=malloc)

# An LCM receiver that validates every handeye channel (used by the integration tests).
add_executable(recv_validate recv_validate.c)
target_compile_options(recv_validate PRIVATE ${HANDEYE_WARN})
target_link_libraries(recv_validate PRIVATE hecommon)
set_target_properties(recv_validate PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/test)

set(he_test_env "HANDEYE_ROOT=${CMAKE_SOURCE_DIR};HANDEYE_BUILD=${CMAKE_BINARY_DIR}")
# Two processes in a private network namespace exchange and validate every message type.
add_test(NAME netns_lcm COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/netns_lcm.sh WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
set(netns_labels integration)
if(HANDEYE_ASAN)
  list(APPEND netns_labels asan)   # recv_validate runs with the sanitizers there
endif()
set_tests_properties(netns_lcm PROPERTIES LABELS "${netns_labels}" TIMEOUT 60 ENVIRONMENT "${he_test_env}")
handeye_serial_if_realtime(netns_lcm "${netns_labels}")

# lcm-spy headless under Xvfb: finds every type, decodes every channel (needs the Java jar).
if(HANDEYE_JAVA)
  add_test(NAME spy_headless COMMAND ${CMAKE_SOURCE_DIR}/.venv/bin/python ${CMAKE_CURRENT_SOURCE_DIR}/spy_headless.py
    WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
  set_tests_properties(spy_headless PROPERTIES LABELS integration TIMEOUT 60 ENVIRONMENT "${he_test_env}")
  handeye_serial_if_realtime(spy_headless integration)
endif()

# Benchmark of decode + validate (run by 'make bench' / tools/handeye bench).
add_executable(bench_common bench_common.c)
target_compile_options(bench_common PRIVATE ${HANDEYE_WARN})
target_link_libraries(bench_common PRIVATE hecommon bench_baseline)
set_target_properties(bench_common PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bench)

# The bench runner (tools/handeye bench) against fake benches.
add_test(NAME bench_runner COMMAND ${CMAKE_SOURCE_DIR}/.venv/bin/python ${CMAKE_CURRENT_SOURCE_DIR}/bench_runner_test.py
  WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
set_tests_properties(bench_runner PROPERTIES LABELS unit TIMEOUT 60 ENVIRONMENT "${he_test_env}")

# geom_cases + test_geom.py: tools/hetools/geom.py against he/geom.h on shared cases.
add_executable(geom_cases geom_cases.c)
target_compile_options(geom_cases PRIVATE ${HANDEYE_WARN})
target_link_libraries(geom_cases PRIVATE hegeom)
set_target_properties(geom_cases PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/test)
add_test(NAME test_geom_py COMMAND ${CMAKE_SOURCE_DIR}/.venv/bin/python
  ${CMAKE_CURRENT_SOURCE_DIR}/test_geom.py WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
set_tests_properties(test_geom_py PROPERTIES LABELS unit TIMEOUT 60 ENVIRONMENT "${he_test_env}")
