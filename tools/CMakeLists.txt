# Host tools: simulator, trace dump, evaluator, trainer, surface decoder, plots.
# CLI11 is found at the top level (CLI11::CLI11).

file(GLOB tool_dirs LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
# common/ first: the others link it.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/common/CMakeLists.txt)
  add_subdirectory(common)
endif()
foreach(dir ${tool_dirs})
  get_filename_component(leaf ${dir} NAME)
  if(IS_DIRECTORY ${dir} AND EXISTS ${dir}/CMakeLists.txt AND NOT leaf STREQUAL "common")
    add_subdirectory(${dir})
  endif()
endforeach()
