handeye_check_test(NAME test_tracker SOURCES test_tracker.cpp LIBS trkcore hrender TIMEOUT 300)
target_include_directories(test_tracker PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
handeye_check_test(NAME test_tracker_lcm SOURCES test_tracker_lcm.cpp
  LIBS hrender hecommon handeye_lcmtypes lcm::lcm LABELS integration TIMEOUT 120)
target_include_directories(test_tracker_lcm PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_SOURCE_DIR}/tracker)
add_dependencies(test_tracker_lcm handeye-tracker)
