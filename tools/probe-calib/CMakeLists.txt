# probe-calib: per-unit calibration (magnetometer 2D / min-max / ellipsoid,
# accelerometer and gyro from rests and turns) into fusion/calibration's blob.
# probe_calib_core is the computation, shared with tests/tools/probe-calib.
find_package(Eigen3 3.4 REQUIRED NO_MODULE)

add_library(probe_calib_core STATIC src/calib.cpp)
probe_target(probe_calib_core)
target_include_directories(probe_calib_core PUBLIC include)
target_link_libraries(probe_calib_core PUBLIC fusion Eigen3::Eigen)

add_executable(probe-calib main.cpp)
probe_target(probe-calib)
target_link_libraries(probe-calib PRIVATE probe_calib_core probe_io probe_calib_file probe_cli CLI11::CLI11)

install(TARGETS probe-calib RUNTIME DESTINATION bin)
