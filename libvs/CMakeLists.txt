# libvs: the hand-eye skill math (C API in include/vs.h, C++17 + Eigen inside, fixed-size) and
# the calibration by tracking the arm (include/vs_calib.h; allocates, never in a control cycle).
add_library(vs STATIC
  src/vs_camera.cpp src/vs_dense.cpp src/vs_estimate.cpp src/vs_skill.cpp src/vs_station.cpp
  src/vs_stability.cpp src/vs_error.cpp src/vs_predict.cpp src/vs_calib.cpp src/vs_calib_verdict.cpp
  src/vs_calib_plan.cpp src/vs_gain.cpp src/vs_null.cpp src/vs_calib_online.cpp src/vs_margin.cpp)
target_include_directories(vs PUBLIC include)
target_compile_features(vs PUBLIC cxx_std_17)
target_compile_options(vs PRIVATE ${HANDEYE_WARN})
# Eigen unoptimised is ~50x slower: keep -O2 in Debug (and the sanitizer build), asserts stay on.
target_compile_options(vs PRIVATE $<$<CONFIG:Debug>:-O2>)
target_link_libraries(vs PRIVATE Eigen3::Eigen PUBLIC hegeom m)
set_target_properties(vs PROPERTIES POSITION_INDEPENDENT_CODE ON LINKER_LANGUAGE CXX)
# C users link a C++ static library: pull the C++ runtime in for them.
target_link_libraries(vs PUBLIC stdc++)

# bench_baseline: the baselines every bench (make bench) prints beside its timing figures, one
# library for them all (C header, C++ inside), at libvs's optimisation level.
add_library(bench_baseline STATIC bench/bench_baseline.cpp)
target_include_directories(bench_baseline PUBLIC bench)
target_compile_options(bench_baseline PRIVATE ${HANDEYE_WARN} $<$<CONFIG:Debug>:-O2>)
target_link_libraries(bench_baseline PRIVATE Eigen3::Eigen PUBLIC stdc++)
set_target_properties(bench_baseline PROPERTIES LINKER_LANGUAGE CXX)

# bench_libvs: per-cycle compute time per skill (make bench).
add_executable(bench_libvs bench/bench_libvs.c)
target_compile_options(bench_libvs PRIVATE ${HANDEYE_WARN})
target_link_libraries(bench_libvs PRIVATE vs bench_baseline m)
set_target_properties(bench_libvs PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bench)
