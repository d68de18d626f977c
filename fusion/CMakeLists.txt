# fusion: attitude sources, filters, position and well path (probe path).
probe_path_library(fusion
  wellpath.cpp
  survey_qc.cpp)
target_include_directories(fusion PUBLIC include)
