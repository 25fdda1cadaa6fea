# hrender: exact-coverage polygon renderer (C API in include/hr/render.h), used by the tracker's
# tests and benchmark and by plant_sim.
add_library(hrender STATIC src/render.c)
target_include_directories(hrender PUBLIC include)
target_compile_options(hrender PRIVATE ${HANDEYE_WARN})
target_link_libraries(hrender PUBLIC m)
set_target_properties(hrender PROPERTIES POSITION_INDEPENDENT_CODE ON)
