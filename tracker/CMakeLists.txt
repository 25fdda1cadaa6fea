add_executable(handeye-tracker trk_main.cpp)
target_compile_options(handeye-tracker PRIVATE ${HANDEYE_WARN})
target_link_libraries(handeye-tracker PRIVATE hecommon handeye_lcmtypes_cpp_if ${OpenCV_LIBS})
target_include_directories(handeye-tracker PRIVATE ${OpenCV_INCLUDE_DIRS})
