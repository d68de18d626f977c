# SLF / SL-KF (fusion/slf.hpp, fusion/slkf.hpp): behaviour on constructed
# inputs, and their accuracy claims through the whole chain.
probe_test(test_slf SOURCES test_slf.cpp test_slkf.cpp LIBS fusion)
probe_test(test_slf_scenarios SOURCES test_slf_scenarios.cpp LIBS probe_eval_core probe_sim_core)
