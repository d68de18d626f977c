#pragma once
// Deterministic random streams for the simulator.
//
// Choice (documented in README.md): every noise source (unit x sensor x axis x
// component, GNSS axis, roll measure, ...) owns a separate `std::mt19937_64`
// seeded from (run seed, stream name) through FNV-1a and splitmix64. Adding a
// stream never shifts the numbers of another one, and two run seeds give
// unrelated streams. std::mt19937_64's output sequence is fixed by the C++
// standard; the standard *distributions* are not (libstdc++ and libc++ differ),
// so normals come from our own Box-Muller on 53-bit uniforms. Results are then
// bit-identical wherever the libm `log`, `sqrt`, `cos`, `sin` agree (glibc on
// x86-64 and aarch64 does).
#include <cstdint>
#include <random>
#include <string_view>

namespace probe::sim {

constexpr uint64_t splitmix64(uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

constexpr uint64_t fnv1a64(std::string_view s) {
  uint64_t h = 0xCBF29CE484222325ull;
  for (char c : s) {
    h ^= static_cast<uint8_t>(c);
    h *= 0x100000001B3ull;
  }
  return h;
}

/// Seed of the stream `name` in the run with seed `run_seed`.
constexpr uint64_t stream_seed(uint64_t run_seed, std::string_view name) {
  return splitmix64(splitmix64(run_seed) ^ fnv1a64(name));
}

/// One named random stream: uniforms and standard normals.
class RandomStream {
 public:
  RandomStream() : RandomStream(0, "default") {}
  RandomStream(uint64_t run_seed, std::string_view name) : engine_(stream_seed(run_seed, name)) {}

  /// Uniform in (0, 1], 53 random bits.
  double uniform() {
    return (static_cast<double>(engine_() >> 11) + 1.0) * (1.0 / 9007199254740992.0);
  }
  /// Standard normal by the Box-Muller transform (pairs; the second is cached).
  double normal();

 private:
  std::mt19937_64 engine_;
  bool have_spare_ = false;
  double spare_ = 0.0;
};

}  // namespace probe::sim
