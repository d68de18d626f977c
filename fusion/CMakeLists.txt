# fusion: attitude sources, filters, position and well path (probe path).
probe_path_library(fusion
  wellpath.cpp
  angles.cpp
  attitude.cpp
  gyro_attitude.cpp
  dual_acc.cpp
  geometry.cpp
  baseline_kf.cpp
  orientation.cpp
  orientation_settings.cpp
  orientation_reanchor.cpp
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
  ahrs.cpp
  ahrs_init.cpp)
target_include_directories(fusion PUBLIC include)
target_link_libraries(fusion PUBLIC mathf)
# Fixed-size Eigen (baseline KF; EIGEN_NO_MALLOC from probe_path_library).
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
target_link_libraries(fusion PUBLIC Eigen3::Eigen)
# The trained SLF / SL-KF tables (anfis/generated/, slf_models.cpp).
target_link_libraries(fusion PUBLIC anfis_models)
# On the Cortex-M4F image (MinSizeRel, -Os) the hottest per-tick filters are
# built -O2: Eigen's fixed-size code and the ANFIS loops rely on inlining that
# -Os withholds. Measured on probe-m4.elf (case1 seed 1001, qemu -icount,
# instructions per tick, bench/README.md); the rest of the image stays -Os for
# flash, the tight budget. GCC takes the last -O on the command line, and
# per-source options come after the configuration's.
#
# What each file's level trades (one file at a time; flash, quiet
# instructions a tick): ahrs.cpp at -O2 costs 1.0 KiB and saves 1.5k
# instructions (it runs for both units every tick). At -Os instead of -O2,
# baseline_kf.cpp would grow the image and cost 3.4k, slf.cpp would save
# 3.2 KiB for +1.0k, slf_models.cpp 2.1 KiB for +1.2k, attitude.cpp 0.9 KiB
# for +0.9k, acc_correction.cpp 0.8 KiB for +1.1k: these stay -O2.
# orientation.cpp is -Os: 1.6 KiB for +0.6k, the cheapest flash there is, so
# ahrs.cpp can stay fast (ahrs_init.cpp, its set-up, is -Os). The rest is
# -Os, where dadkf.cpp saves
# 2.2 KiB for +0.3k, dual_acc.cpp 1.4 KiB for +0.2k, slkf.cpp 1.5 KiB for
# +0.06k, angles.cpp 1.3 KiB for +0.15k and position.cpp 0.4 KiB for no
# measurable instructions; gyro_attitude.cpp, shock_gate.cpp and
# calibration.cpp likewise. slf_models.cpp at -O3 would save 2.6k
# instructions for 13 KiB of flash.
if(NOT PROBE_HOST)
  set_source_files_properties(
    ahrs.cpp attitude.cpp baseline_kf.cpp orientation_settings.cpp slf.cpp slf_models.cpp
    acc_correction.cpp acc_corr_models.cpp
    PROPERTIES COMPILE_OPTIONS "-O2")
endif()
