#pragma once
// Physical values a simulated IMU senses at one sample instant, and the source
// that provides them. The simulated chip quantizes and saturates these into its
// output registers exactly as the ADIS16448 would.
#include <cstdint>

namespace hal::sim {

struct PhysicalSample {
  float gyro_dps[3] = {0.0f, 0.0f, 0.0f};     ///< angular rate, sensor axes
  float accel_g[3] = {0.0f, 0.0f, 1.0f};      ///< specific force, sensor axes (at rest, z up: +1 g)
  float mag_mgauss[3] = {0.0f, 0.0f, 0.0f};   ///< magnetic field, sensor axes
  float baro_mbar = 1013.25f;
  float temp_c = 25.0f;
};

/// Where a simulated chip gets its physics. `sample_at` is called once per
/// output sample with the sample instant on the hal::Clock timebase; it returns
/// false when the source is exhausted (the chip then stops producing
/// data-ready edges and the data-ready wait reports kEndOfStream).
class SampleSource {
 protected:
  // Not owned through this interface: a protected non-virtual destructor keeps
  // the MCU image free of deleting destructors (and so of operator delete).
  ~SampleSource() = default;

 public:
  virtual bool sample_at(int64_t t_ns, PhysicalSample& out) = 0;
};

/// Built-in deterministic source for runs without a sample CSV (and for the
/// Cortex-M4 image): a slow rotation about the sensor z axis at
/// `rate_dps`, gravity along -z (sensor z up, so the accelerometer reads the
/// specific force +1 g on z), Earth field of the thesis's site (DESIGN §4),
/// for `duration_s` seconds from t = 0 (before t = 0 it holds the t = 0 values).
class BuiltinSource final : public SampleSource {
 public:
  explicit BuiltinSource(float rate_dps = 10.0f, float duration_s = 10.0f, float temp_c = 25.0f)
      : rate_dps_(rate_dps), duration_s_(duration_s), temp_c_(temp_c) {}
  bool sample_at(int64_t t_ns, PhysicalSample& out) override;

 private:
  float rate_dps_;
  float duration_s_;
  float temp_c_;
};

}  // namespace hal::sim
