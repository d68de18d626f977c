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
