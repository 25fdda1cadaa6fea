add_library(dmn_scene STATIC dmn_scene.c)
target_compile_options(dmn_scene PRIVATE ${HANDEYE_WARN})
target_link_libraries(dmn_scene PUBLIC hecommon vs m)

handeye_check_test(NAME test_daemon SOURCES test_daemon.c LIBS dmn dmn_scene TIMEOUT 120)
# Heap allocations inside a cycle (libvs's vs_skill_step and the daemon's dmn_ctl_cycle) counted.
handeye_check_test(NAME test_alloc SOURCES test_alloc.c LIBS dmn dmn_scene TIMEOUT 120)
# The online calibration: libvs's one-camera solve and dmn_online on synthetic frames.
handeye_check_test(NAME test_online SOURCES test_online.c LIBS dmn TIMEOUT 120)
handeye_check_test(NAME test_daemon_lcm SOURCES test_daemon_lcm.c LIBS dmn_scene
  LABELS integration TIMEOUT 300)
add_dependencies(test_daemon_lcm handeyed)

add_executable(bench_daemon bench_daemon.c)
target_compile_options(bench_daemon PRIVATE ${HANDEYE_WARN})
target_link_libraries(bench_daemon PRIVATE dmn dmn_scene bench_baseline)
set_target_properties(bench_daemon PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bench)
add_dependencies(bench_daemon handeyed)
