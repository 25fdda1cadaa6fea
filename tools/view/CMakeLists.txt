# handeye-view: the operator's window (OpenCV HighGUI), docs/tracker.md "The operator's window".
add_executable(handeye-view view_main.cpp view_bus.cpp view_cmd.cpp view_draw.cpp view_pick.cpp)
target_compile_options(handeye-view PRIVATE ${HANDEYE_WARN})
target_link_libraries(handeye-view PRIVATE trkcore hecommon handeye_lcmtypes lcm::lcm opencv_highgui)
