handeye_check_test(NAME test_tracker SOURCES test_tracker.cpp LIBS trkcore hrender TIMEOUT 300)
target_include_directories(test_tracker PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
