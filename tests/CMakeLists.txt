# Host tests (GoogleTest), one folder per module under test (tests/README.md).
find_package(GTest REQUIRED)
include(GoogleTest)

# probe_test_tmpdir(<var> <name>): the ENVIRONMENT property that gives test
# executable <name> its own scratch folder in the build tree (gtest's
# TempDir() reads TEST_TMPDIR). Without it every test wrote to /tmp/, where a
# second checkout's run, or a stale file from an older build, could be read
# back as this run's output.
function(probe_test_tmpdir var name)
  set(dir ${CMAKE_BINARY_DIR}/test-tmp/${name})
  file(MAKE_DIRECTORY ${dir})
  set(${var} "TEST_TMPDIR=${dir}/" PARENT_SCOPE)
endfunction()

# probe_test(<name> <sources...> LIBS <libs...>): a GoogleTest executable
# registered with ctest (one ctest entry per TEST).
function(probe_test name)
  cmake_parse_arguments(PT "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${PT_SOURCES})
  probe_target(${name})
  target_link_libraries(${name} PRIVATE ${PT_LIBS} GTest::gtest GTest::gtest_main)
  probe_test_tmpdir(env ${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300 ENVIRONMENT "${env}")
endfunction()

# Every folder below holding a CMakeLists.txt is a suite's, at the path of the
# module it tests (tests/README.md); a suite's folder holds no other. The
# exceptions are tests/hal/cortexm and tests/firmware/mcu: their images are
# the cross build's (the top-level CMakeLists.txt adds them there).
file(GLOB_RECURSE suite_lists RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/CMakeLists.txt)
list(SORT suite_lists)
foreach(list ${suite_lists})
  get_filename_component(dir ${list} DIRECTORY)
  if(dir AND NOT dir STREQUAL "hal/cortexm" AND NOT dir STREQUAL "firmware/mcu")
    add_subdirectory(${dir})
  endif()
endforeach()

# House rule: the code and its documents say what the project does now; git
# keeps the history (scripts/check-present-tense.sh lists any line that
# narrates it). Exit 77 outside a git work tree: skipped.
add_test(NAME house.present_tense COMMAND ${CMAKE_SOURCE_DIR}/scripts/check-present-tense.sh)
set_tests_properties(house.present_tense PROPERTIES SKIP_RETURN_CODE 77)

# House rules on the probe path: no source file over 700 lines, no function
# over 100 (scripts/check-sizes.sh, Universal Ctags); every #include of every
# C/C++ file keeps to the floors of DESIGN §2, tools above host above the probe
# path (scripts/check-layers.sh, the floors in its header).
# Exit 77 outside a git work tree: skipped.
add_test(NAME house.sizes COMMAND ${CMAKE_SOURCE_DIR}/scripts/check-sizes.sh)
add_test(NAME house.layers COMMAND ${CMAKE_SOURCE_DIR}/scripts/check-layers.sh)
set_tests_properties(house.sizes house.layers PROPERTIES SKIP_RETURN_CODE 77)
