add_executable(handeye-plant sim_main.c)
target_compile_options(handeye-plant PRIVATE ${HANDEYE_WARN})
target_link_libraries(handeye-plant PRIVATE hecommon)
