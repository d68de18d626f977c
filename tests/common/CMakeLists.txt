# test_common: helpers shared by the test suites (header-only).
add_library(test_common INTERFACE)
target_include_directories(test_common INTERFACE include)
