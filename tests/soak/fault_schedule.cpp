#include "fault_schedule.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "adis16448/registers.hpp"

namespace soak {

namespace {

constexpr double kTickS = 1.0 / 204.8;
/// The dropout that makes the driver re-initialise a unit before a wrong
/// PROD_ID or a failing self-test can show (both are read at bring-up only).
constexpr double kDropoutS = 0.5;
/// Register frames come with the driver's round-robin configuration check,
/// one every config_check_every (20) samples: N frames take about N * 0.1 s.
constexpr double kRegisterFrameS = 0.1;
constexpr double kShortestS = 0.05;

/// DIAG_STAT error bits a chip can raise (adis16448/registers.hpp).
constexpr uint16_t kDiagBits[] = {
    adis16448::diag::kZAcclSelfTest, adis16448::diag::kYAcclSelfTest, adis16448::diag::kXAcclSelfTest,
    1u << 12, 1u << 11, 1u << 10,  // gyro self-test bits (kGyroSelfTestMask)
    adis16448::diag::kFlashChecksum, adis16448::diag::kSelfTestError, adis16448::diag::kOverrange,
    adis16448::diag::kSpiFailure, adis16448::diag::kFlashUpdateFail, adis16448::diag::kBaroTest,
    adis16448::diag::kMagTest,
};

bool hits(const Fault& f, int u) { return (f.units & (1u << u)) != 0; }

}  // namespace

const char* to_string(FaultKind k) {
  switch (k) {
    case FaultKind::kCorruptBursts: return "corrupt bursts";
    case FaultKind::kBadCrc: return "bad CRC";
    case FaultKind::kCorruptFrames: return "corrupt frames";
    case FaultKind::kStuck: return "stuck";
    case FaultKind::kDead: return "dead";
    case FaultKind::kNoDataReady: return "no data-ready";
    case FaultKind::kForceDiag: return "DIAG bits";
    case FaultKind::kWrongProdId: return "wrong PROD_ID";
    case FaultKind::kSelfTestFails: return "failing self-test";
  }
  return "?";
}

FaultSchedule::FaultSchedule(const FaultScheduleSettings& s) {
  std::mt19937 rng(s.seed);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  std::exponential_distribution<double> gap(1.0 / s.mean_gap_s);
  // Log-uniform: as many faults of 0.05-0.5 s as of 5-50 s.
  const auto log_uniform = [&](double lo, double hi) { return lo * std::pow(hi / lo, uniform(rng)); };
  const auto count = [&](uint32_t hi) { return static_cast<uint32_t>(std::lround(log_uniform(1.0, hi))); };

  std::array<FaultKind, kFaultKinds> first{};
  for (int i = 0; i < kFaultKinds; ++i) first[static_cast<size_t>(i)] = static_cast<FaultKind>(i);
  std::shuffle(first.begin(), first.end(), rng);

  bool both_dead = false;
  for (double t = s.first_s + gap(rng); t < s.last_s - 1.0; t += gap(rng)) {
    Fault f;
    f.start_s = t;
    f.kind = faults_.size() < first.size() ? first[faults_.size()]
                                           : static_cast<FaultKind>(std::uniform_int_distribution<int>(0, kFaultKinds - 1)(rng));
    const double pick = uniform(rng);
    f.units = pick < s.both_share ? kBothUnits : pick < 0.5 + 0.5 * s.both_share ? kUnitA : kUnitB;
    double duration = log_uniform(kShortestS, s.max_duration_s);
    switch (f.kind) {
      case FaultKind::kCorruptBursts:
        f.count = count(64);
        duration = f.count * kTickS + 0.1;
        break;
      case FaultKind::kBadCrc:  // up to ~5 s of nothing but bad CRCs
        f.count = count(1000);
        duration = f.count * kTickS + 0.1;
        break;
      case FaultKind::kCorruptFrames:
        f.count = count(16);
        duration = f.count * kRegisterFrameS + 0.5;
        break;
      case FaultKind::kDead:
        f.value = uniform(rng) < 0.5 ? 0x0000 : 0xFFFF;
        // The first one takes both units out for seconds, so even a short
        // run ticks on the watchdog with no unit at all.
        if (!both_dead) {
          f.units = kBothUnits;
          duration = std::max(duration, 3.0);
          both_dead = true;
        }
        break;
      case FaultKind::kForceDiag: {
        std::uniform_int_distribution<size_t> bit(0, std::size(kDiagBits) - 1);
        f.value = kDiagBits[bit(rng)];
        if (uniform(rng) < 0.3) f.value = static_cast<uint16_t>(f.value | kDiagBits[bit(rng)]);
        break;
      }
      case FaultKind::kWrongProdId:
        do {
          f.value = static_cast<uint16_t>(std::uniform_int_distribution<uint32_t>(0, 0xFFFF)(rng));
        } while (f.value == adis16448::kProdId);
        duration = std::max(duration, 2.0 * kDropoutS);
        break;
      case FaultKind::kSelfTestFails:
        duration = std::max(duration, 2.0 * kDropoutS);
        break;
      case FaultKind::kStuck:
      case FaultKind::kNoDataReady:
        break;
    }
    f.end_s = std::min(t + duration, s.last_s);
    faults_.push_back(f);
  }
}

std::array<uint32_t, kFaultKinds> FaultSchedule::count_per_kind() const {
  std::array<uint32_t, kFaultKinds> n{};
  for (const Fault& f : faults_) ++n[static_cast<size_t>(f.kind)];
  return n;
}

uint32_t FaultSchedule::on_both() const {
  return static_cast<uint32_t>(std::count_if(faults_.begin(), faults_.end(), [](const Fault& f) { return f.units == kBothUnits; }));
}

uint32_t FaultSchedule::overlapping_other_unit() const {
  uint32_t n = 0;
  for (size_t i = 0; i < faults_.size(); ++i) {
    for (size_t j = 0; j < i; ++j) {
      const Fault &f = faults_[i], &g = faults_[j];
      if (g.end_s > f.start_s && (g.units & f.units) != g.units) {
        ++n;
        break;
      }
    }
  }
  return n;
}

std::string FaultSchedule::summary() const {
  std::string s = "faults " + std::to_string(faults_.size()) + " (";
  const auto n = count_per_kind();
  for (int k = 0; k < kFaultKinds; ++k) {
    if (k > 0) s += ", ";
    s += std::string(to_string(static_cast<FaultKind>(k))) + " " + std::to_string(n[static_cast<size_t>(k)]);
  }
  uint32_t a = 0, b = 0;
  double longest = 0.0;
  for (const Fault& f : faults_) {
    a += f.units == kUnitA;
    b += f.units == kUnitB;
    longest = std::max(longest, f.end_s - f.start_s);
  }
  char tail[160];
  std::snprintf(tail, sizeof tail, "), on A %u, on B %u, on both %u, starting inside a fault of the other unit %u, longest %.1f s",
                a, b, on_both(), overlapping_other_unit(), longest);
  return s + tail;
}

FaultInjector::FaultInjector(const FaultSchedule& schedule, hal::sim::Adis16448Faults* a, hal::sim::Adis16448Faults* b)
    : faults_(schedule.faults()), chip_{a, b} {}

void FaultInjector::advance(double t_s) {
  while (next_ < faults_.size() && faults_[next_].start_s <= t_s) {
    const Fault& f = faults_[next_];
    for (int u = 0; u < 2; ++u) {
      if (!hits(f, u)) continue;
      hal::sim::Adis16448Faults& c = *chip_[u];
      if (f.kind == FaultKind::kCorruptBursts) c.corrupt_next_bursts += f.count;
      if (f.kind == FaultKind::kBadCrc) c.bad_crc_next_bursts += f.count;
      if (f.kind == FaultKind::kCorruptFrames) c.corrupt_next_frames += f.count;
    }
    active_.push_back(next_++);
  }
  for (size_t i = 0; i < active_.size();) {
    const Fault& f = faults_[active_[i]];
    if (f.end_s > t_s) {
      ++i;
      continue;
    }
    // Cleared: what is left of the N bursts / frames goes too (the unit may
    // have been down and never read them).
    for (int u = 0; u < 2; ++u) {
      if (!hits(f, u)) continue;
      hal::sim::Adis16448Faults& c = *chip_[u];
      if (f.kind == FaultKind::kCorruptBursts) c.corrupt_next_bursts -= std::min(c.corrupt_next_bursts, f.count);
      if (f.kind == FaultKind::kBadCrc) c.bad_crc_next_bursts -= std::min(c.bad_crc_next_bursts, f.count);
      if (f.kind == FaultKind::kCorruptFrames) c.corrupt_next_frames -= std::min(c.corrupt_next_frames, f.count);
      last_clear_s_[u] = t_s;
    }
    active_[i] = active_.back();
    active_.pop_back();
  }
  // The level faults, from what is active now (every tick: cheap, and the
  // chip consumes a failing self-test, which stays armed while its fault lasts).
  for (int u = 0; u < 2; ++u) {
    hal::sim::Adis16448Faults& c = *chip_[u];
    c.stuck = c.dead = c.no_data_ready = c.self_test_fails = false;
    c.force_diag = 0;
    c.prod_id = adis16448::kProdId;
    c.dead_miso = 0x0000;
    for (size_t i : active_) {
      const Fault& f = faults_[i];
      if (!hits(f, u)) continue;
      const bool dropout = t_s - f.start_s < kDropoutS;
      switch (f.kind) {
        case FaultKind::kStuck: c.stuck = true; break;
        case FaultKind::kDead:
          c.dead = true;
          c.dead_miso = f.value;
          break;
        case FaultKind::kNoDataReady: c.no_data_ready = true; break;
        case FaultKind::kForceDiag: c.force_diag = static_cast<uint16_t>(c.force_diag | f.value); break;
        case FaultKind::kWrongProdId:
          c.dead |= dropout;
          if (!dropout) c.prod_id = f.value;
          break;
        case FaultKind::kSelfTestFails:
          c.dead |= dropout;
          c.self_test_fails |= !dropout;
          break;
        default: break;
      }
    }
  }
}

std::string FaultInjector::active(int u) const {
  std::string s;
  for (size_t i : active_) {
    const Fault& f = faults_[i];
    if (!hits(f, u)) continue;
    char b[96];
    std::snprintf(b, sizeof b, "%s%s (%.1f-%.1f s)", s.empty() ? "" : ", ", to_string(f.kind), f.start_s, f.end_s);
    s += b;
  }
  return s.empty() ? "none" : s;
}

bool FaultInjector::recent(int u, double t_s, double grace_s) const {
  for (size_t i : active_) {
    if (hits(faults_[i], u)) return true;
  }
  return t_s - last_clear_s_[u] < grace_s;
}

}  // namespace soak
