#include "heading/deviation.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <cmath>
#include <numbers>

#include "heading/heading.hpp"

namespace magcal {

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

Eigen::Matrix<double, 5, 1> smith_row(double heading_deg) {
    const double p = heading_deg * kDeg;
    Eigen::Matrix<double, 5, 1> r;
    r << 1.0, std::sin(p), std::cos(p), std::sin(2 * p), std::cos(2 * p);
    return r;
}

SmithCoefficients solve(const Eigen::Matrix<double, 5, 5>& nn, const Eigen::Matrix<double, 5, 1>& rhs) {
    SmithCoefficients c;
    c.abcde.fill(kNaN);
    const auto ev = Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 5, 5>>(nn, Eigen::EigenvaluesOnly).eigenvalues();
    if (!(ev(0) > 1e-9 * ev(4))) return c;
    const Eigen::Matrix<double, 5, 1> s = nn.ldlt().solve(rhs);
    for (int i = 0; i < 5; ++i) c.abcde[size_t(i)] = s(i);
    return c;
}

int bin_of(double heading_deg) {
    return int(std::floor(wrap_360(heading_deg + 7.5) / 15.0)) % kDeviationBins;
}

}  // namespace

double SmithCoefficients::evaluate(double heading_deg) const { return smith_row(heading_deg).dot(
    Eigen::Map<const Eigen::Matrix<double, 5, 1>>(abcde.data())); }

bool SmithCoefficients::valid() const { return std::isfinite(abcde[0]); }

SmithCoefficients fit_smith(std::span<const double> heading_deg, std::span<const double> deviation_deg) {
    Eigen::Matrix<double, 5, 5> nn = Eigen::Matrix<double, 5, 5>::Zero();
    Eigen::Matrix<double, 5, 1> rhs = Eigen::Matrix<double, 5, 1>::Zero();
    for (size_t i = 0; i < heading_deg.size() && i < deviation_deg.size(); ++i) {
        if (!std::isfinite(heading_deg[i]) || !std::isfinite(deviation_deg[i])) continue;
        const auto r = smith_row(heading_deg[i]);
        nn += r * r.transpose();
        rhs += r * deviation_deg[i];
    }
    return solve(nn, rhs);
}

DeviationAccumulator::DeviationAccumulator() = default;

void DeviationAccumulator::Side::add(double ref, double dev) {
    const int b = bin_of(ref);
    sum[size_t(b)] += dev;
    ++n[size_t(b)];
    const auto r = smith_row(ref);
    nn += r * r.transpose();
    rhs += r * dev;
}

void DeviationAccumulator::add(double reference_deg, double before_deg, double after_deg) {
    if (!std::isfinite(reference_deg)) return;
    if (std::isfinite(before_deg)) before_.add(reference_deg, wrap_180(before_deg - reference_deg));
    if (std::isfinite(after_deg)) after_.add(reference_deg, wrap_180(after_deg - reference_deg));
    ++count_;
}

DeviationTable DeviationAccumulator::table() const {
    DeviationTable t;
    t.max_before_deg = t.max_after_deg = kNaN;
    for (int i = 0; i < kDeviationBins; ++i) {
        t.heading_deg[size_t(i)] = 15.0 * i;
        const auto mean = [&](const Side& s) { return s.n[size_t(i)] ? s.sum[size_t(i)] / double(s.n[size_t(i)]) : kNaN; };
        t.before_deg[size_t(i)] = mean(before_);
        t.after_deg[size_t(i)] = mean(after_);
        for (auto [v, m] : {std::pair{t.before_deg[size_t(i)], &t.max_before_deg}, std::pair{t.after_deg[size_t(i)], &t.max_after_deg}})
            if (std::isfinite(v) && !(std::abs(v) <= *m)) *m = std::abs(v);
    }
    t.before_coefficients = solve(before_.nn, before_.rhs);
    t.after_coefficients = solve(after_.nn, after_.rhs);
    return t;
}

DeviationTable predicted_deviation(const Calibration& fitted, const Calibration& before, double horizontal_uT,
                                   double vertical_uT, const Mat3& level_from_sensor) {
    DeviationAccumulator acc;
    const Mat3 a = fitted.distortion();
    const double z = std::isfinite(vertical_uT) ? vertical_uT : 0.0;
    for (int d = 0; d < 360; ++d) {
        const double p = d * kDeg;
        const Vec3 h_level(horizontal_uT * std::cos(p), -horizontal_uT * std::sin(p), z);
        const Vec3 raw = a * (level_from_sensor.transpose() * h_level) + fitted.bias_uT;
        const Vec3 seen = level_from_sensor * before.apply(raw);
        acc.add(double(d), magnetic_heading_level(seen), kNaN);
    }
    return acc.table();
}

DeviationTable turn_deviation(std::span<const Vec3> raw_uT, std::span<const Vec3> gravity_sensor,
                              const Calibration& reference, const Calibration& before, const Calibration& after,
                              const Mat3& mounting) {
    DeviationAccumulator acc;
    const Vec3 level = mounting.transpose() * Vec3::UnitZ();
    for (size_t i = 0; i < raw_uT.size(); ++i) {
        const Vec3 g = gravity_sensor.size() == raw_uT.size() ? gravity_sensor[i] : gravity_sensor.empty() ? level : gravity_sensor[0];
        if (!raw_uT[i].allFinite() || !g.allFinite()) continue;
        const Vec3 gp = mounting * g;
        auto heading = [&](const Calibration& c) { return magnetic_heading_tilted(mounting * c.apply(raw_uT[i]), gp); };
        acc.add(heading(reference), heading(before), heading(after));
    }
    return acc.table();
}

}  // namespace magcal
