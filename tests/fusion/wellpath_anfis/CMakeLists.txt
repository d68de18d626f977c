# The field65 well path: the two-level ANFIS filter
# (fusion/wellpath_anfis*, thesis §5.2.1-5.2.3) and probe-eval's "wellpath"
# scores on field65 seeds 9001-9005 (never trained on).
probe_test(test_wellpath_anfis
  SOURCES test_wellpath_anfis.cpp
  LIBS fusion)

probe_test(test_wellpath_field65
  SOURCES test_field65.cpp
  LIBS probe_eval_core probe_sim_core)
