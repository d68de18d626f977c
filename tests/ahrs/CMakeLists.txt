# The full-attitude filter and the tool fusion (fusion/ahrs*), on synthetic
# motion with exact truth: any attitude, rotation about the tool axis,
# disturbances, bad input.
probe_test(test_ahrs
  SOURCES test_ahrs.cpp
  LIBS fusion)
