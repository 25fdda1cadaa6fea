handeye_check_test(NAME test_tracker SOURCES test_tracker.cpp LIBS trkcore hrender TIMEOUT 300)
target_include_directories(test_tracker PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
handeye_check_test(NAME test_tracker_lcm SOURCES test_tracker_lcm.cpp
  LIBS hrender hecommon handeye_lcmtypes lcm::lcm LABELS integration TIMEOUT 120)
target_include_directories(test_tracker_lcm PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_SOURCE_DIR}/tracker)
add_dependencies(test_tracker_lcm handeye-tracker)

add_executable(bench_tracker bench_tracker.cpp)
target_compile_options(bench_tracker PRIVATE ${HANDEYE_WARN})
target_include_directories(bench_tracker PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(bench_tracker PRIVATE trkcore hrender bench_baseline)
set_target_properties(bench_tracker PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bench)

# the acquisition from images: the shipped scenes rendered by plant_sim's own renderer
handeye_check_test(NAME test_acquire SOURCES test_acquire.cpp LIBS trkcore handeye_plant hrender TIMEOUT 300)
target_include_directories(test_acquire PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
add_dependencies(test_acquire handeye-acquire)

# the midline (centreline between two side lines) on the screwdriver scene as plant_sim renders it
handeye_check_test(NAME test_midline SOURCES test_midline.cpp LIBS trkcore handeye_plant hrender TIMEOUT 300)
target_include_directories(test_midline PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
