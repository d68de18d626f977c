# Orientation sources, dual-accelerometer rate and the baseline KF
# (fusion/orientation*, attitude*, gyro_attitude*, dual_acc*, baseline_kf*, angles*),
# checked on probe-sim data (noiseless for exactness, default noise for case1).
probe_test(test_fusion_orientation
  SOURCES
    test_angles.cpp
    test_attitude.cpp
    test_gyro.cpp
    test_dual_acc.cpp
    test_core.cpp
    test_case1.cpp
    test_shock_gate.cpp
  LIBS fusion probe_sim_core)
