handeye_check_test(NAME test_common SOURCES test_common.c LIBS hecommon)
