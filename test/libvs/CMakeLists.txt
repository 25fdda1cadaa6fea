# test_libvs: libvs through its C API (Jacobians, estimators, closed loops, Appendix B, stability).
handeye_check_test(NAME test_libvs
  SOURCES test_libvs.c tl_util.c ${CMAKE_SOURCE_DIR}/tools/stability-map/stab2d_check.c
  LIBS vs m TIMEOUT 120)
target_include_directories(test_libvs PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_SOURCE_DIR}/tools/stability-map)
