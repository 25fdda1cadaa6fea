# test_libvs: libvs through its C API (Jacobians, estimators, closed loops, Appendix B, stability).
handeye_check_test(NAME test_libvs
  SOURCES test_libvs.c tl_util.c ${CMAKE_SOURCE_DIR}/tools/stability-map/stab2d_check.c
  LIBS vs m TIMEOUT 120)
target_include_directories(test_libvs PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_SOURCE_DIR}/tools/stability-map)
# test_margin: the online stability margin (vs_margin_*) against eq. 26 (vs_stability_eigs).
handeye_check_test(NAME test_margin SOURCES test_margin.c tl_util.c LIBS vs m TIMEOUT 120)
target_include_directories(test_margin PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
# test_calib: calibration by tracking the arm (vs_calib.h) and the handeye-calib-solve CLI.
handeye_check_test(NAME test_calib SOURCES test_calib.c tc_scene.c tl_util.c
  LIBS vs hecommon m TIMEOUT 300)
target_include_directories(test_calib PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
add_dependencies(test_calib handeye-calib-solve)
# The report's Tables 1 and 2 (paper-tables --json) against the report: a regression test.
add_test(NAME test_paper_tables COMMAND ${CMAKE_SOURCE_DIR}/.venv/bin/python
  ${CMAKE_CURRENT_SOURCE_DIR}/test_paper_tables.py WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
set_tests_properties(test_paper_tables PROPERTIES LABELS unit TIMEOUT 120
  ENVIRONMENT "HANDEYE_ROOT=${CMAKE_SOURCE_DIR};HANDEYE_BUILD=${CMAKE_BINARY_DIR}")
# calib-accuracy: the calibration's accuracy over noise realisations (docs/figures/calib-accuracy.txt
# by 'make figures'); test_calib_accuracy checks the file is current and the figures within bounds.
add_executable(calib-accuracy calib_accuracy.c tc_scene.c tl_util.c)
target_link_libraries(calib-accuracy PRIVATE vs hecommon m)
target_include_directories(calib-accuracy PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
add_test(NAME test_calib_accuracy COMMAND ${CMAKE_SOURCE_DIR}/.venv/bin/python
  ${CMAKE_CURRENT_SOURCE_DIR}/test_calib_accuracy.py WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
set_tests_properties(test_calib_accuracy PROPERTIES LABELS unit TIMEOUT 300
  ENVIRONMENT "HANDEYE_ROOT=${CMAKE_SOURCE_DIR};HANDEYE_BUILD=${CMAKE_BINARY_DIR}")
