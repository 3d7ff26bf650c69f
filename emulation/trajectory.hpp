#pragma once
// Orientation trajectories of a rigid platform: attitude(t) is the rotation platform -> world (NED).
// A sensor's view of the Earth field is  h_sensor = mountingᵀ · R(t)ᵀ · field_ned.
// Everything is seeded and deterministic: the same seed gives the same path in every process.
#include <cstdint>
#include <memory>
#include <vector>

#include "common/types.hpp"

namespace magcal::emu {

class Trajectory {
public:
    virtual ~Trajectory() = default;
    // Rotation platform -> world (NED) at time t_s >= 0.
    virtual Quat attitude(double t_s) const = 0;
};

// A smooth random rotation path that covers the sphere of directions (a hand-waved platform),
// turning at about rate_dps.
std::unique_ptr<Trajectory> make_sweep(double rate_dps, std::uint64_t seed);
// The same, laid out for a known field (world frame): the field direction seen by the platform then
// covers the sphere evenly (as a person waving the platform while watching the coverage would).
// The overload without a field assumes a field along NED down.
std::unique_ptr<Trajectory> make_sweep(double rate_dps, std::uint64_t seed, const Vec3& field_ned);
// Level turns about the down axis at rate_dps, starting at yaw0_deg.
std::unique_ptr<Trajectory> make_yaw(double rate_dps, double yaw0_deg = 0.0);
// A fixed attitude (roll, pitch, yaw in degrees, aerospace ZYX order).
std::unique_ptr<Trajectory> make_still(const Vec3& attitude_rpy_deg);

// One phase of a scripted trajectory.
struct Phase {
    enum class Kind { sweep, yaw, still } kind = Kind::still;
    double seconds = 0.0;
    double rate_dps = 60.0;
    Vec3 attitude_rpy_deg = Vec3::Zero();  // start attitude for yaw, fixed attitude for still
};
// Phases run one after the other; the last one continues forever. Attitude is continuous between
// sweep/yaw phases where possible.
std::unique_ptr<Trajectory> make_phases(std::vector<Phase> phases, std::uint64_t seed);
// With the sweep phases laid out for a known field (see make_sweep).
std::unique_ptr<Trajectory> make_phases(std::vector<Phase> phases, std::uint64_t seed, const Vec3& field_ned);

// Roll, pitch, yaw (degrees, ZYX) -> rotation platform -> NED.
Quat rpy_deg_to_quat(const Vec3& rpy_deg);
// The inverse: roll, yaw in (−180, 180], pitch in [−90, 90] (degrees).
Vec3 quat_to_rpy_deg(const Quat& q);

}  // namespace magcal::emu
