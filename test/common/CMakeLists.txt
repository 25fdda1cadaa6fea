handeye_check_test(NAME test_common SOURCES test_common.c LIBS hecommon)
handeye_check_test(NAME test_loop SOURCES test_loop.c LIBS hecommon)
