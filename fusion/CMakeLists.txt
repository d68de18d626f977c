# fusion: attitude sources, filters, position and well path (probe path).
probe_path_library(fusion
  wellpath.cpp
  angles.cpp
  attitude.cpp
  gyro_attitude.cpp
  dual_acc.cpp
  baseline_kf.cpp
  orientation.cpp
  calibration.cpp
  survey_qc.cpp
  position.cpp
  dadkf.cpp
  survey.cpp
  slf.cpp
  slkf.cpp
  slf_models.cpp
  acc_correction.cpp
  acc_corr_models.cpp
  wellpath_anfis.cpp
  shock_gate.cpp
  tool_attitude.cpp
  ahrs.cpp)
target_include_directories(fusion PUBLIC include)
# fusion_trig: fusion/trig.hpp on its own (header-only float sin/cos/tan,
# free of the rest of fusion) for probe-path code below fusion: hal/sim's
# built-in source, so newlib's sinf/cosf leave the M4 image altogether.
add_library(fusion_trig INTERFACE)
target_include_directories(fusion_trig INTERFACE include)
# Fixed-size Eigen (baseline KF; EIGEN_NO_MALLOC from probe_path_library).
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
target_link_libraries(fusion PUBLIC Eigen3::Eigen)
# The trained SLF / SL-KF tables (anfis/generated/, slf_models.cpp).
target_link_libraries(fusion PUBLIC anfis_models)
# On the Cortex-M4F image (MinSizeRel, -Os) the per-tick filters are built
# -O2: Eigen's fixed-size code and the ANFIS loops rely on inlining that -Os
# withholds. Measured on probe-m4.elf (qemu -icount, instructions per tick,
# bench/README.md); the rest of the image stays -Os for flash. GCC takes the
# last -O on the command line, and per-source options come after the
# configuration's.
if(NOT PROBE_HOST)
  set_source_files_properties(
    angles.cpp attitude.cpp dual_acc.cpp baseline_kf.cpp orientation.cpp
    position.cpp slf.cpp slkf.cpp slf_models.cpp acc_correction.cpp acc_corr_models.cpp
    PROPERTIES COMPILE_OPTIONS "-O2")
  # slf_models.cpp at -O3 would save 2.6k instructions for 13 KiB of flash
  # (the 13 model loops unrolled): it stays -O2. dadkf.cpp (the per-axis
  # form) at -O3 would cost 512 B of flash for 1.2k instructions a tick
  # (6.7k -> 5.5k): -O2. gyro_attitude.cpp, shock_gate.cpp and
  # calibration.cpp are not listed, so they stay -Os (gyro_attitude.cpp
  # saves 640 B for 0.5k instructions): the image is close to its 128 KB of
  # flash and has more room in instructions (bench/README.md).
  set_source_files_properties(dadkf.cpp PROPERTIES COMPILE_OPTIONS "-O2")
endif()
