# Dynamic-acceleration correction (fusion/acc_correction.hpp, thesis §3.3.2)
# and its use by the OrientationCore: exactness on constructed rotations,
# accuracy on non-training case1 seeds, never NaN.
probe_test(test_acc_correction SOURCES test_acc_correction.cpp LIBS fusion probe_sim_core)
target_include_directories(test_acc_correction PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../orientation)
