# anfis/ inference and coverage, tools/probe-train (trainer, exports, CLI, --verify) and the
# fuzzylite cross-check of every exported .fis.
find_package(PkgConfig REQUIRED)
pkg_check_modules(FUZZYLITE REQUIRED IMPORTED_TARGET fuzzylite)

probe_test(test_anfis
  SOURCES test_inference.cpp test_trainer.cpp test_cli.cpp test_fuzzylite.cpp test_coverage.cpp
  LIBS anfis anfis_models anfis_train PkgConfig::FUZZYLITE test_common)
target_compile_definitions(test_anfis PRIVATE
  PROBE_TRAIN_BIN="$<TARGET_FILE:probe-train>"
  PROBE_REPO_DIR="${CMAKE_SOURCE_DIR}")
add_dependencies(test_anfis probe-train)

# DESIGN.md §6: the committed tables regenerate byte for byte.
add_test(NAME anfis_verify COMMAND probe-train --verify --repo ${CMAKE_SOURCE_DIR})

# The committed training data are what today's chain exports
# (test_training_data.cpp): the first run of each list in a few seconds, and
# every run (label "long", PROBE_LONG_TESTS=1).
add_executable(test_training_data test_training_data.cpp)
probe_target(test_training_data)
target_link_libraries(test_training_data PRIVATE test_common GTest::gtest GTest::gtest_main)
target_compile_definitions(test_training_data PRIVATE
  PROBE_REPO_DIR="${CMAKE_SOURCE_DIR}"
  PROBE_BUILD_DIR="${CMAKE_BINARY_DIR}")
add_dependencies(test_training_data probe-eval)
probe_test_tmpdir(training_env test_training_data)
add_test(NAME anfis_training_data_tolerance
  COMMAND test_training_data --gtest_filter=TrainingData.CellMatchIsOneUnitInTheFourthDigit:TrainingData.OnlyTheSelfFedColumnsAreLenient:TrainingData.ALenientColumnStillCountsItsDifferences)
add_test(NAME anfis_training_data_fresh COMMAND test_training_data --gtest_filter=TrainingData.FirstRunsMatchTodaysChain)
add_test(NAME anfis_training_data_fresh_long COMMAND test_training_data --gtest_filter=TrainingData.EveryRunMatchesTodaysChain)
set_tests_properties(anfis_training_data_tolerance anfis_training_data_fresh PROPERTIES ENVIRONMENT "${training_env}")
set_tests_properties(anfis_training_data_fresh_long PROPERTIES ENVIRONMENT "${training_env}" LABELS long TIMEOUT 600)
