# trkcore: the tracker's modules (edge segments, features, config, image sources, frame checks),
# linked by the executable, its tests and its benchmark.
add_library(trkcore STATIC trk_edge.cpp trk_track.cpp trk_config.cpp trk_source.cpp)
target_include_directories(trkcore PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${OpenCV_INCLUDE_DIRS})
target_compile_options(trkcore PRIVATE ${HANDEYE_WARN})
target_link_libraries(trkcore PUBLIC vs hecommon handeye_lcmtypes ${OpenCV_LIBS})

add_executable(handeye-tracker trk_main.cpp)
target_compile_options(handeye-tracker PRIVATE ${HANDEYE_WARN})
target_link_libraries(handeye-tracker PRIVATE trkcore hecommon handeye_lcmtypes)
