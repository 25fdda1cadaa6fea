handeye_check_test(NAME test_render SOURCES test_render.c LIBS hrender TIMEOUT 60)
