# hal_trace: SPI trace file format, recording decorators and replay (host only:
# it uses files, std::string and the heap freely).
add_library(hal_trace STATIC
  crc32.cpp
  format.cpp
  text.cpp
  recorder.cpp
  replay.cpp)
probe_target(hal_trace)
target_include_directories(hal_trace PUBLIC include)
target_link_libraries(hal_trace PUBLIC hal PRIVATE mathf)
