# test_common: the shared process scaffolding and the geometry core (suite geom).
handeye_check_test(NAME test_common SOURCES test_common.c test_geom.c LIBS hecommon vs)
target_include_directories(test_common PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
# geom_cases + test_geom.py: tools/hetools/geom.py against he/geom.h on shared cases.
add_executable(geom_cases geom_cases.c)
target_compile_options(geom_cases PRIVATE ${HANDEYE_WARN})
target_link_libraries(geom_cases PRIVATE hegeom)
set_target_properties(geom_cases PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/test)
add_test(NAME test_geom_py COMMAND ${CMAKE_SOURCE_DIR}/.venv/bin/python
  ${CMAKE_CURRENT_SOURCE_DIR}/test_geom.py WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
set_tests_properties(test_geom_py PROPERTIES LABELS unit TIMEOUT 60
  ENVIRONMENT "HANDEYE_ROOT=${CMAKE_SOURCE_DIR};HANDEYE_BUILD=${CMAKE_BINARY_DIR}")
