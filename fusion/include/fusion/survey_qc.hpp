#pragma once
// Single-station MWD survey QC (../shared/reference/wellpath.md §4): total
// gravity, total magnetic field and dip of one survey against reference
// values, each with a tolerance, and a verdict. Probe path: float, no heap,
// no exceptions; never NaN/Inf (bad input gives QcVerdict::kInvalid).
#include <cstdint>

namespace fusion::wellpath {

/// Reference values for the site and date, normally from a geomagnetic model
/// (BGGM, IGRF/WMM, IFR: wellpath.md §4) and the local gravity. The defaults
/// are the thesis's Calgary site (DESIGN.md §4: B = 56125 nT, Bh = 16115 nT,
/// field pointing down) and 1 g; set them for the real site.
struct QcReference {
  float gravity_g = 1.0f;
  float field_mgauss = 561.25f;  ///< 56125 nT (1 mgauss = 100 nT)
  float dip_deg = 73.3139f;      ///< acos(16115/56125), positive = field points down
};

/// Acceptance half-widths (|measured − reference| ≤ tolerance passes).
/// Defaults from wellpath.md §4: Btotal ±300 nT and dip ±0.25° (ISCWSA eBook
/// §22.1); Gtotal ±3 mg (welleng's default, the only G figure given there).
/// Field practice also uses ±350 nT / ±0.3–0.5°, or ±3σ of the tool's
/// ISCWSA error model, which depend on site and attitude: pass your own.
struct QcTolerance {
  float gravity_g = 0.003f;
  float field_mgauss = 3.0f;  ///< 300 nT
  float dip_deg = 0.25f;
};

enum class QcVerdict : uint8_t {
  kPass = 0,  ///< all three checks within tolerance
  kFail,      ///< at least one check outside: see QcResult::failed
  kInvalid,   ///< input non-finite, zero vector, or reference/tolerance unusable
};

/// Bits of QcResult::failed.
enum QcCheck : uint8_t {
  kQcGravity = 1u << 0,
  kQcField = 1u << 1,
  kQcDip = 1u << 2,
};

struct QcResult {
  QcVerdict verdict = QcVerdict::kInvalid;
  uint8_t failed = 0;          ///< QcCheck bits (0 unless kFail)
  float gtotal_g = 0.0f;       ///< measured |G|
  float btotal_mgauss = 0.0f;  ///< measured |B|
  float dip_deg = 0.0f;        ///< measured dip, positive down
  float gravity_error_g = 0.0f;       ///< measured − reference
  float field_error_mgauss = 0.0f;
  float dip_error_deg = 0.0f;
};

const char* to_string(QcVerdict v);

/// QC of one survey from the raw vectors, both in the same sensor axes:
/// `accel_g` is the accelerometer's specific force (at rest it points up,
/// +1 g on an upward axis, as the ADIS16448 reads), `mag_mgauss` the field.
///   Gtotal = |a|, Btotal = |B|,
///   dip = atan2(g·B, |g × B|) with g = −a pointing down (the asin form of
///   wellpath.md §4 with the sign fixed down-positive; atan2 stays accurate
///   near ±90°, where asin loses half its digits).
/// Vectors are scaled by their largest component first, so no input
/// overflows.
QcResult survey_qc(const float (&accel_g)[3], const float (&mag_mgauss)[3], const QcReference& ref = {},
                   const QcTolerance& tol = {});

/// The comparison alone, for values computed elsewhere.
QcResult survey_qc_values(float gtotal_g, float btotal_mgauss, float dip_deg, const QcReference& ref = {},
                          const QcTolerance& tol = {});

}  // namespace fusion::wellpath
