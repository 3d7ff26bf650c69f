#pragma once
// Magnetic disturbance tests for one calibrated platform-frame sample (uncertainty.md §3 covariances).
//
//   norm test: | |h| − Hm | > k·σ_r + norm_margin_uT,   σ_r² = nᵀ Σ_p n,  n = h/|h|
//   dip test (gravity known): | dip − I | > k·σ_dip + dip_margin_deg,
//              dip = asin(h·ĝ/|h|),  σ_dip² = J Σ_p Jᵀ,  J = ∂dip/∂h = (ĝ/|h| − (h·ĝ) h/|h|³)/cos(dip)
// k (`sigmas`) makes a false alarm rare (5σ: ~6e-7 per test for Gaussian noise); the margins absorb what
// the noise model does not hold: the model's own error against the local field (WMM: ~0.15 µT in F,
// crustal anomalies), the accelerometer's tilt error.
#include <cstdint>

#include "common/types.hpp"
#include "geo/magnetic_field.hpp"
#include "heading/heading.hpp"

namespace magcal {

// The reference the tests compare with: the geomagnetic model at the platform's position.
struct FieldReference {
    double total_uT = 0.0;          // Hm = F
    double horizontal_uT = 0.0;     // H
    double inclination_deg = 0.0;   // I, positive down
    double declination_deg = 0.0;   // D, positive east
    bool valid = false;             // the model result was valid (geo::GeomagneticField::valid)

    static FieldReference from(const geo::GeomagneticField& f);
    // A reference from a known NED field vector (µT), e.g. the simulator's truth.
    static FieldReference from_ned(const Vec3& field_ned_uT);
};

struct DisturbanceOptions {
    double sigmas = 5.0;            // k
    double norm_margin_uT = 1.0;
    double dip_margin_deg = 1.0;
};

enum DisturbanceFlag : std::uint32_t {
    kDisturbNone = 0,
    kDisturbNorm = 1u << 0,         // |h| departs from Hm
    kDisturbDip = 1u << 1,          // dip departs from the model inclination
    kDisturbOutlier = 1u << 2,      // the vector disagrees with the array consensus (array_heading.hpp)
};

struct SensorDisturbance {
    std::uint32_t flags = kDisturbNone;
    double norm_error_uT = 0.0;     // |h| − Hm
    double norm_limit_uT = 0.0;     // k·σ_r + margin
    double dip_error_deg = kNaN;    // dip − I; NaN without gravity
    double dip_limit_deg = kNaN;
};

// Where a disturbance seems to come from.
enum class DisturbanceScope {
    none,      // no sensor flagged
    local,     // some sensors flagged, the array as a whole agrees with the model: those sensors or a
               // source near them (a magnet, a screw, a motor next to that sensor)
    external,  // the consensus itself departs from the model (most sensors see it): the environment
               // (steel structure, vehicle, power line) or a wrong location/model
};
const char* to_string(DisturbanceScope s);

// gravity_platform nullptr: only the norm test runs.
SensorDisturbance check_disturbance(const Vec3& h_platform_uT, const Mat3& sigma_platform,
                                    const Vec3* gravity_platform, const FieldReference& ref,
                                    const DisturbanceOptions& options = {});

}  // namespace magcal
