# handeye-plant: the simulated arm, scene and cameras. The modules form the library
# handeye_plant, shared by the executable, the tests (test/plant_sim) and bench_plant.
add_library(handeye_plant STATIC sim_arm.c sim_blocks.c sim_ctrl.c sim_scene.c sim_camera.c
  sim_config.c sim_world.c sim_budget.c sim_frame.c sim_cavity.c)
target_include_directories(handeye_plant PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(handeye_plant PRIVATE ${HANDEYE_WARN})
target_link_libraries(handeye_plant PUBLIC hecommon handeye_lcmtypes hrender vs PkgConfig::ODE lcm::lcm m)

add_executable(handeye-plant sim_main.c)
target_compile_options(handeye-plant PRIVATE ${HANDEYE_WARN})
target_link_libraries(handeye-plant PRIVATE handeye_plant)

add_executable(bench_plant bench_plant.c)
target_compile_options(bench_plant PRIVATE ${HANDEYE_WARN})
target_link_libraries(bench_plant PRIVATE handeye_plant bench_baseline)
set_target_properties(bench_plant PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bench)
