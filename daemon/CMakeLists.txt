# handeyed: the controller daemon. The modules are a static library so that the tests and
# the benchmark drive the same code in-process.
add_library(dmn STATIC dmn_config.c dmn_task.c dmn_features.c dmn_skill.c dmn_margin.c dmn_ctl.c
  dmn_online.c dmn_daemon.c dmn_grip.c dmn_secondary.c)
target_include_directories(dmn PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(dmn PRIVATE ${HANDEYE_WARN})
target_link_libraries(dmn PUBLIC hecommon vs m)

add_executable(handeyed dmn_main.c)
target_compile_options(handeyed PRIVATE ${HANDEYE_WARN})
target_link_libraries(handeyed PRIVATE dmn)
