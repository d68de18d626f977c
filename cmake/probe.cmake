# Shared build settings for every probe target.

# Warnings on every target of ours (not third-party code); errors under CI=true.
set(PROBE_WARNINGS -Wall -Wextra -Wshadow -Wconversion -Wdouble-promotion)
if("$ENV{CI}" STREQUAL "true")
  list(APPEND PROBE_WARNINGS -Werror)
endif()

# probe_target(<target>): apply warnings and the probe-path rules.
function(probe_target target)
  target_compile_options(${target} PRIVATE ${PROBE_WARNINGS})
endfunction()

# probe_path_library(<name> <sources...>): a library that runs on the probe.
# On the Cortex-M4F it is built without exceptions/RTTI (toolchain flags) and
# with EIGEN_NO_MALLOC, so any hidden heap use fails at compile or run time.
function(probe_path_library name)
  add_library(${name} STATIC ${ARGN})
  probe_target(${name})
  target_compile_definitions(${name} PUBLIC EIGEN_NO_MALLOC)
endfunction()
