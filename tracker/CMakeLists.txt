# trkcore: the tracker's modules (edge segments, features, config, image sources, frame checks,
# acquisition from images), linked by the executables, their tests and the benchmark.
add_library(trkcore STATIC trk_edge.cpp trk_track.cpp trk_config.cpp trk_source.cpp trk_acquire.cpp)
target_include_directories(trkcore PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${OpenCV_INCLUDE_DIRS})
target_compile_options(trkcore PRIVATE ${HANDEYE_WARN})
# no HighGUI (Qt) here: only handeye-view opens a window
target_link_libraries(trkcore PUBLIC hecommon handeye_lcmtypes vs
  opencv_core opencv_imgproc opencv_imgcodecs opencv_videoio)

add_executable(handeye-tracker trk_main.cpp)
target_compile_options(handeye-tracker PRIVATE ${HANDEYE_WARN})
target_link_libraries(handeye-tracker PRIVATE trkcore hecommon handeye_lcmtypes)

add_executable(handeye-acquire trk_acquire_main.cpp)
target_compile_options(handeye-acquire PRIVATE ${HANDEYE_WARN})
target_link_libraries(handeye-acquire PRIVATE trkcore hecommon)
