# adis16448_regs: the register map, shared with the simulated chip.
add_library(adis16448_regs INTERFACE)
target_include_directories(adis16448_regs INTERFACE include)

# adis16448: the driver (probe path).
probe_path_library(adis16448 adis16448.cpp)
target_include_directories(adis16448 PUBLIC include)
target_link_libraries(adis16448 PUBLIC hal adis16448_regs)
