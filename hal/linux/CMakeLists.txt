# hal_linux: the board backend (spidev, libgpiod v1, termios/RS485, SocketCAN,
# the probe.toml loader). Host only: standard library, heap and exceptions
# inside, none of them escaping through a hal:: interface call.
find_package(PkgConfig REQUIRED)
pkg_check_modules(GPIOD REQUIRED IMPORTED_TARGET libgpiod)
find_package(tomlplusplus REQUIRED)

# hal_linux_toml: the words of a TOML file's error lines (hal/linux/toml_text.hpp,
# header-only), the board's probe.toml loader's and tools/common's settings files'.
add_library(hal_linux_toml INTERFACE)
target_include_directories(hal_linux_toml INTERFACE include)
target_link_libraries(hal_linux_toml INTERFACE tomlplusplus::tomlplusplus)

add_library(hal_linux STATIC
  src/sys.cpp
  src/clock.cpp
  src/spi.cpp
  src/gpiod_v1.cpp
  src/gpio.cpp
  src/serial.cpp
  src/can.cpp
  src/config.cpp
  src/board.cpp)
probe_target(hal_linux)
target_include_directories(hal_linux PUBLIC include)
target_link_libraries(hal_linux PUBLIC hal PRIVATE PkgConfig::GPIOD hal_linux_toml)
