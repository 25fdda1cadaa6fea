# handeye-calib-solve: calibration by tracking the arm (vs_calib.h) from an observation file, and
# the planner of its poses (docs/libvs.md, "Calibration").
add_executable(handeye-calib-solve cal_main.c cal_solve.c cal_plan.c cal_obsfile.c cal_out.c)
target_compile_options(handeye-calib-solve PRIVATE ${HANDEYE_WARN})
target_link_libraries(handeye-calib-solve PRIVATE vs hecommon m)
