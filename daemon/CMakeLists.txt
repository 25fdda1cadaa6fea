add_executable(handeyed dmn_main.c)
target_compile_options(handeyed PRIVATE ${HANDEYE_WARN})
target_link_libraries(handeyed PRIVATE hecommon)
