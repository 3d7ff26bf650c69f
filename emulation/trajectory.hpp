#pragma once
// Orientation trajectories of a rigid platform: attitude(t) is the rotation platform -> world (NED).
// A sensor's view of the Earth field is  h_sensor = mountingᵀ · R(t)ᵀ · field_ned.
// Everything is seeded and deterministic: the same seed gives the same path in every process.
#include <cstdint>
#include <memory>
#include <vector>

#include "common/types.hpp"

namespace magcal::emu {

struct Motion {
    double north_m = 0.0, east_m = 0.0;   // from the start position
    double speed_mps = 0.0;               // over ground
    double course_deg = 0.0;              // [0, 360), true north; the heading while driving (no crab)
};

class Trajectory {
public:
    virtual ~Trajectory() = default;
    // Rotation platform -> world (NED) at time t_s >= 0.
    virtual Quat attitude(double t_s) const = 0;
    // Where the platform is and how it moves (north/east metres from its start, ground speed, course):
    // every trajectory but "drive" stays where it started.
    virtual Motion motion(double t_s) const { (void)t_s; return {}; }
};

// A smooth random rotation path that covers the sphere of directions (a hand-waved platform),
// turning at about rate_dps.
std::unique_ptr<Trajectory> make_sweep(double rate_dps, std::uint64_t seed);
// The same, laid out for a known field (world frame): the field direction seen by the platform then
// covers the sphere evenly (as a person waving the platform while watching the coverage would).
// The overload without a field assumes a field along NED down.
std::unique_ptr<Trajectory> make_sweep(double rate_dps, std::uint64_t seed, const Vec3& field_ned);
// A level vehicle: straight legs (length uniform in [0.5, 1.5]·leg_s) joined by turns of 30..150° either
// way at turn_dps, at a constant speed_mps; heading = course, starting at yaw0_deg, seeded.
struct DriveOptions {
    double speed_mps = 12.0;
    double leg_s = 15.0;
    double turn_dps = 12.0;
};
std::unique_ptr<Trajectory> make_drive(const DriveOptions& options, std::uint64_t seed, double yaw0_deg = 0.0);
// Level turns about the down axis at rate_dps, starting at yaw0_deg.
std::unique_ptr<Trajectory> make_yaw(double rate_dps, double yaw0_deg = 0.0);
// A fixed attitude (roll, pitch, yaw in degrees, aerospace ZYX order).
std::unique_ptr<Trajectory> make_still(const Vec3& attitude_rpy_deg);

// One phase of a scripted trajectory.
struct Phase {
    enum class Kind { sweep, yaw, still, drive } kind = Kind::still;
    double seconds = 0.0;
    double rate_dps = 60.0;
    Vec3 attitude_rpy_deg = Vec3::Zero();  // start attitude for yaw, fixed attitude for still
    DriveOptions drive;                    // for drive (its start heading: attitude_rpy_deg's yaw)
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
