// Orientation trajectories (see trajectory.hpp). Every trajectory is a closed-form function of t, so
// attitude(t) costs O(1) at any t, is thread-safe, and gives the same value in every process.
#include "emulation/trajectory.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "emulation/simulator.hpp"

namespace magcal::emu {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

Quat axis_angle(double angle_rad, const Vec3& axis) { return Quat(Eigen::AngleAxisd(angle_rad, axis)); }

Quat zyx(double roll_rad, double pitch_rad, double yaw_rad) {
    return axis_angle(yaw_rad, Vec3::UnitZ()) * axis_angle(pitch_rad, Vec3::UnitY()) *
           axis_angle(roll_rad, Vec3::UnitX());
}

// Sweep: a spherical spiral of the field direction. With C a rotation taking the field direction f̂ to
// body z, R(t) = Cᵀ·Ry(β(t))·Rz(α(t)) makes the sensor-frame field d = Rᵀf̂ = Rz(−α)·Ry(−β)·z: a fast
// spin α about body z (one turn per 360/rate s) while the polar angle β advances at 1/19 of that rate,
// so d runs pole to pole in 9.5 turns (57 s at 60 °/s) and the next pass falls exactly between the
// turns of the last one (half-integer turns per pass): the sphere is covered at ~9.5° spacing in
// ~114 s. The body angular velocity α'·z + β'·Rz(−α)·y has the constant norm rate_dps. The seed picks
// the start phases, the spin sense and the turn about the field; the path is otherwise systematic.
class SweepTrajectory final : public Trajectory {
public:
    SweepTrajectory(double rate_dps, std::uint64_t seed, const Vec3& field_ned) {
        constexpr double kTurnsPerPass2 = 19.0;   // 2 × 9.5 turns per pole-to-pole pass
        const double r = rate_dps * kDeg / std::sqrt(1.0 + 1.0 / (kTurnsPerPass2 * kTurnsPerPass2));
        auto u = [&](std::uint64_t k) { return uniform_from_key(seed, 0x5eed, k); };  // [0,1)
        spin_rate_ = r * (u(0) < 0.5 ? 1.0 : -1.0);
        spin0_ = 2 * std::numbers::pi * u(1);
        polar_rate_ = r / kTurnsPerPass2;
        polar0_ = 2 * std::numbers::pi * u(2);
        const Vec3 f = field_ned.norm() > 0 ? Vec3(field_ned.normalized()) : Vec3::UnitZ();
        const Quat c = axis_angle(2 * std::numbers::pi * u(3), Vec3::UnitZ()) * Quat::FromTwoVectors(f, Vec3::UnitZ());
        c_inverse_ = c.conjugate();
    }

    Quat attitude(double t_s) const override {
        const double two_pi = 2 * std::numbers::pi;   // wrap the angles so large t keeps full precision
        const double spin = std::remainder(spin0_ + spin_rate_ * t_s, two_pi);
        const double polar = std::remainder(polar0_ + polar_rate_ * t_s, two_pi);
        return (c_inverse_ * axis_angle(polar, Vec3::UnitY()) * axis_angle(spin, Vec3::UnitZ())).normalized();
    }

private:
    double spin_rate_, spin0_, polar_rate_, polar0_;
    Quat c_inverse_;
};

// Level (or fixed roll/pitch) turns about the down axis: R = Rz(yaw0 + rate·t)·Ry(pitch)·Rx(roll).
class YawTrajectory final : public Trajectory {
public:
    YawTrajectory(double rate_dps, const Vec3& start_rpy_deg)
        : rate_rad_(rate_dps * kDeg), yaw0_rad_(start_rpy_deg.z() * kDeg),
          tilt_(zyx(start_rpy_deg.x() * kDeg, start_rpy_deg.y() * kDeg, 0.0)) {}
    Quat attitude(double t_s) const override {
        // Wrap the angle ourselves so large t keeps full precision in the sine/cosine.
        const double yaw = std::remainder(yaw0_rad_ + rate_rad_ * t_s, 2 * std::numbers::pi);
        return axis_angle(yaw, Vec3::UnitZ()) * tilt_;
    }

private:
    double rate_rad_, yaw0_rad_;
    Quat tilt_;
};

// Drive: a level vehicle on straight legs joined by turns, at constant speed. The schedule (leg lengths,
// turn angles and senses, from counter-based numbers of the seed) is laid out once, with the heading and
// position at the start of every piece, so attitude(t) and motion(t) are a binary search plus closed
// forms (a line, or an arc of radius v/ω). It covers at least 12 h or 20000 pieces; after the last one the
// vehicle goes straight on.
class DriveTrajectory final : public Trajectory {
public:
    DriveTrajectory(const DriveOptions& o, std::uint64_t seed, double yaw0_deg) : speed_(o.speed_mps) {
        const double turn_rate = std::max(1e-3, std::abs(o.turn_dps)) * kDeg;
        const double leg = std::max(0.1, o.leg_s);
        Piece p{0.0, yaw0_deg * kDeg, 0.0, 0.0, 0.0};
        constexpr double kCoverS = 12 * 3600.0;
        constexpr std::size_t kMaxPieces = 20000;
        for (std::uint64_t k = 0; p.t0 < kCoverS && pieces_.size() < kMaxPieces; ++k) {
            auto u = [&](std::uint64_t j) { return uniform_from_key(seed, 0xd21e, 4 * k + j); };
            const bool turn = (k & 1) != 0;
            double duration;
            if (turn) {
                const double angle = (30.0 + 120.0 * u(0)) * kDeg;
                p.rate = (u(1) < 0.5 ? -1.0 : 1.0) * turn_rate;
                duration = angle / turn_rate;
            } else {
                p.rate = 0.0;
                duration = leg * (0.5 + u(0));
            }
            pieces_.push_back(p);
            const Motion end = at(p, duration);
            p = Piece{p.t0 + duration, p.heading + p.rate * duration, end.north_m, end.east_m, 0.0};
        }
        p.rate = 0.0;
        pieces_.push_back(p);   // straight on forever
    }

    Quat attitude(double t_s) const override {
        const Piece& p = piece(t_s);
        return axis_angle(std::remainder(p.heading + p.rate * (t_s - p.t0), 2 * std::numbers::pi), Vec3::UnitZ());
    }
    Motion motion(double t_s) const override {
        const Piece& p = piece(t_s);
        return at(p, std::max(0.0, t_s - p.t0));
    }

private:
    struct Piece {
        double t0, heading, north, east, rate;   // rate: rad/s, 0 on a leg
    };
    const Piece& piece(double t_s) const {
        auto it = std::upper_bound(pieces_.begin(), pieces_.end(), t_s, [](double t, const Piece& q) { return t < q.t0; });
        return it == pieces_.begin() ? pieces_.front() : *(it - 1);
    }
    Motion at(const Piece& p, double tau) const {
        Motion m;
        const double psi = p.heading + p.rate * tau;
        if (p.rate == 0.0) {
            m.north_m = p.north + speed_ * tau * std::cos(p.heading);
            m.east_m = p.east + speed_ * tau * std::sin(p.heading);
        } else {   // an arc: d(north)/dτ = v·cos ψ, d(east)/dτ = v·sin ψ with ψ = ψ0 + ω·τ
            const double r = speed_ / p.rate;
            m.north_m = p.north + r * (std::sin(psi) - std::sin(p.heading));
            m.east_m = p.east + r * (std::cos(p.heading) - std::cos(psi));
        }
        m.speed_mps = speed_;
        double c = std::fmod(psi / kDeg, 360.0);
        m.course_deg = c < 0 ? c + 360.0 : c;
        return m;
    }
    double speed_;
    std::vector<Piece> pieces_;
};

class StillTrajectory final : public Trajectory {
public:
    explicit StillTrajectory(const Quat& q) : q_(q) {}
    Quat attitude(double) const override { return q_; }

private:
    Quat q_;
};

// Scripted phases. A sweep phase starts where the previous phase ended (the first one at its
// attitude_rpy_deg) and blends into its spiral (slerp with a smoothstep weight, over at least 1 s and
// long enough that the blend adds at most ~1.5·rate); yaw and still phases use their own
// attitude_rpy_deg, so they are continuous when the script's attitudes agree.
class PhasedTrajectory final : public Trajectory {
public:
    PhasedTrajectory(std::vector<Phase> phases, std::uint64_t seed, const Vec3& field_ned) {
        if (phases.empty()) phases.push_back(Phase{});
        double start = 0.0, position_north = 0.0, position_east = 0.0;
        Quat previous_end = rpy_deg_to_quat(phases.front().attitude_rpy_deg);
        for (std::size_t k = 0; k < phases.size(); ++k) {
            const Phase& p = phases[k];
            Segment seg;
            seg.start_s = start;
            switch (p.kind) {
                case Phase::Kind::sweep: {
                    seg.path = make_sweep(p.rate_dps, mix_seed(seed, k), field_ned);
                    seg.blend_from = previous_end;
                    const double angle_deg = previous_end.angularDistance(seg.path->attitude(0.0)) / kDeg;
                    seg.blend_s = std::max(1.0, 1.5 * angle_deg / std::max(1.0, std::abs(p.rate_dps)));
                    break;
                }
                case Phase::Kind::yaw:
                    seg.path = std::make_unique<YawTrajectory>(p.rate_dps, p.attitude_rpy_deg);
                    break;
                case Phase::Kind::still: seg.path = make_still(p.attitude_rpy_deg); break;
                case Phase::Kind::drive:
                    seg.path = make_drive(p.drive, mix_seed(seed, k), p.attitude_rpy_deg.z());
                    break;
            }
            const bool last = k + 1 == phases.size();
            const double length = last ? 0.0 : std::max(0.0, p.seconds);
            seg.north_m = position_north;
            seg.east_m = position_east;
            const Motion end = seg.path->motion(length);
            position_north += end.north_m;
            position_east += end.east_m;
            previous_end = seg.at(start + length);
            start += length;
            segments_.push_back(std::move(seg));
        }
    }

    Quat attitude(double t_s) const override {
        std::size_t k = 0;   // the last segment whose start is <= t (a handful of phases: linear scan)
        while (k + 1 < segments_.size() && segments_[k + 1].start_s <= t_s) ++k;
        return segments_[k].at(t_s);
    }
    Motion motion(double t_s) const override {
        std::size_t k = 0;
        while (k + 1 < segments_.size() && segments_[k + 1].start_s <= t_s) ++k;
        const Segment& seg = segments_[k];
        Motion m = seg.path->motion(std::max(0.0, t_s - seg.start_s));
        m.north_m += seg.north_m;
        m.east_m += seg.east_m;
        return m;
    }

private:
    struct Segment {
        double start_s = 0.0;
        std::unique_ptr<Trajectory> path;
        Quat blend_from = Quat::Identity();
        double blend_s = 0.0;   // 0: no blend
        double north_m = 0.0, east_m = 0.0;   // where the platform was when the segment began
        Quat at(double t_s) const {
            const double local = std::max(0.0, t_s - start_s);
            const Quat q = path->attitude(local);
            if (local >= blend_s) return q;
            const double x = local / blend_s;
            return blend_from.slerp(x * x * (3.0 - 2.0 * x), q).normalized();
        }
    };
    std::vector<Segment> segments_;
};

}  // namespace

Quat rpy_deg_to_quat(const Vec3& rpy_deg) { return zyx(rpy_deg.x() * kDeg, rpy_deg.y() * kDeg, rpy_deg.z() * kDeg); }

Vec3 quat_to_rpy_deg(const Quat& q) {
    const Mat3 r = q.normalized().toRotationMatrix();   // R = Rz(yaw)·Ry(pitch)·Rx(roll)
    const double pitch = std::asin(std::clamp(-r(2, 0), -1.0, 1.0));
    const double roll = std::atan2(r(2, 1), r(2, 2));
    const double yaw = std::atan2(r(1, 0), r(0, 0));
    return Vec3(roll, pitch, yaw) / kDeg;
}

std::unique_ptr<Trajectory> make_sweep(double rate_dps, std::uint64_t seed) {
    return make_sweep(rate_dps, seed, Vec3::UnitZ());
}

std::unique_ptr<Trajectory> make_sweep(double rate_dps, std::uint64_t seed, const Vec3& field_ned) {
    return std::make_unique<SweepTrajectory>(rate_dps, seed, field_ned);
}

std::unique_ptr<Trajectory> make_drive(const DriveOptions& options, std::uint64_t seed, double yaw0_deg) {
    return std::make_unique<DriveTrajectory>(options, seed, yaw0_deg);
}

std::unique_ptr<Trajectory> make_yaw(double rate_dps, double yaw0_deg) {
    return std::make_unique<YawTrajectory>(rate_dps, Vec3(0.0, 0.0, yaw0_deg));
}

std::unique_ptr<Trajectory> make_still(const Vec3& attitude_rpy_deg) {
    return std::make_unique<StillTrajectory>(rpy_deg_to_quat(attitude_rpy_deg));
}

std::unique_ptr<Trajectory> make_phases(std::vector<Phase> phases, std::uint64_t seed) {
    return make_phases(std::move(phases), seed, Vec3::UnitZ());
}

std::unique_ptr<Trajectory> make_phases(std::vector<Phase> phases, std::uint64_t seed, const Vec3& field_ned) {
    return std::make_unique<PhasedTrajectory>(std::move(phases), seed, field_ned);
}

}  // namespace magcal::emu
