# mathf: float maths for the probe path (Vec3f, trig, constants, finite()),
# and the little-endian fields of the binary formats; header-only; fusion,
# hal/sim and hal/trace stand on it.
add_library(mathf INTERFACE)
target_include_directories(mathf INTERFACE include)
