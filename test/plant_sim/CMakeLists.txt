handeye_check_test(NAME test_plant SOURCES test_plant.c LIBS handeye_plant TIMEOUT 240)
