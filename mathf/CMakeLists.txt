# mathf: float maths for the probe path (Vec3f, trig, constants, finite()),
# header-only; fusion and hal/sim stand on it.
add_library(mathf INTERFACE)
target_include_directories(mathf INTERFACE include)
