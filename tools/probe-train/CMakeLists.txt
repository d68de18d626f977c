# probe-train: ANFIS trainer (host only): library anfis_train + the executable.
find_package(Eigen3 3.4 REQUIRED NO_MODULE)

add_library(anfis_train STATIC
  src/detmath.cpp
  src/dataset.cpp
  src/fis.cpp
  src/train.cpp
  src/export.cpp
  src/app.cpp)
probe_target(anfis_train)
target_include_directories(anfis_train PUBLIC include)
target_link_libraries(anfis_train PUBLIC Eigen3::Eigen CLI11::CLI11 PRIVATE probe_io probe_cli)
# Reproducible floating point for `probe-train --verify` (README.md): no fused
# multiply-add contraction, and Eigen's scalar code paths (the same summation
# order with SSE, AVX or NEON). PUBLIC: every user of these Eigen types must
# agree on the vectorisation setting.
target_compile_options(anfis_train PUBLIC -ffp-contract=off)
target_compile_definitions(anfis_train PUBLIC EIGEN_DONT_VECTORIZE
  PRIVATE PROBE_TRAIN_REPO_DIR="${CMAKE_SOURCE_DIR}")

add_executable(probe-train src/main.cpp)
probe_target(probe-train)
target_link_libraries(probe-train PRIVATE anfis_train)
