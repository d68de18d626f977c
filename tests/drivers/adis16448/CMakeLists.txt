probe_test(test_driver SOURCES test_driver.cpp LIBS adis16448 hal_sim)
