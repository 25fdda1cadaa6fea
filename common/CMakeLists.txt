# libhegeom: the one geometry (he/geom.h: SO(3) exp/log, quaternions, look-at), libm only, so
# that libvs (no LCM), hecommon and the plant all link it.
add_library(hegeom STATIC src/geom.c)
target_include_directories(hegeom PUBLIC include)
target_compile_options(hegeom PRIVATE ${HANDEYE_WARN})
target_link_libraries(hegeom PUBLIC m)
set_target_properties(hegeom PROPERTIES POSITION_INDEPENDENT_CODE ON)

# libhecommon: logging, clocks, channel names, command line, signals, heartbeat, config,
# message validation. Shared by the three processes and the tests.
add_library(hecommon STATIC
  src/log.c src/time.c src/channels.c src/proc.c src/loop.c src/config.c src/camera_cfg.c src/validate.c src/cmdseq.c)
target_include_directories(hecommon PUBLIC include)
target_compile_options(hecommon PRIVATE ${HANDEYE_WARN})
target_link_libraries(hecommon PUBLIC hegeom handeye_lcmtypes lcm::lcm m)
set_target_properties(hecommon PROPERTIES POSITION_INDEPENDENT_CODE ON)
