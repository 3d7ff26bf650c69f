#pragma once
// Compass deviation: the card a marine compass swing produces, and Archibald Smith's coefficients.
//   deviation δ(ψ) = compass heading − reference heading (degrees, wrapped to (−180, 180]), tabulated every
//   15° of the reference heading ψ, before and after calibration;
//   Smith's approximate form  δ(ψ) = A + B sinψ + C cosψ + D sin2ψ + E cos2ψ  (A: misalignment, B/C: hard
//   iron fore-aft/athwartships, D/E: soft iron), fitted by least squares over all pairs given.
// Bins without data are NaN. Memory: fixed arrays; the pairs are summed as they come.
#include <array>
#include <span>

#include "model/calibration.hpp"

namespace magcal {

struct SmithCoefficients {
    std::array<double, 5> abcde;  // A, B, C, D, E in degrees (NaN when fewer than 5 independent headings)
    double evaluate(double heading_deg) const;
    bool valid() const;
};

// Least squares over (reference heading, deviation) pairs.
SmithCoefficients fit_smith(std::span<const double> heading_deg, std::span<const double> deviation_deg);

inline constexpr int kDeviationBins = 24;  // every 15°

struct DeviationTable {
    std::array<double, kDeviationBins> heading_deg{};  // 0, 15, …, 345
    std::array<double, kDeviationBins> before_deg{};   // mean deviation in the bin (±7.5°), NaN when empty
    std::array<double, kDeviationBins> after_deg{};
    SmithCoefficients before_coefficients;
    SmithCoefficients after_coefficients;
    double max_before_deg;  // largest |bin mean|, NaN without data
    double max_after_deg;
};

// Sums deviation pairs into the 15° bins and the Smith normal equations.
class DeviationAccumulator {
public:
    DeviationAccumulator();
    // reference, compass heading before and after calibration (degrees); NaN parts are skipped.
    void add(double reference_deg, double before_deg, double after_deg);
    DeviationTable table() const;
    long count() const { return count_; }

private:
    struct Side {
        std::array<double, kDeviationBins> sum{};
        std::array<long, kDeviationBins> n{};
        Eigen::Matrix<double, 5, 5> nn = Eigen::Matrix<double, 5, 5>::Zero();
        Eigen::Matrix<double, 5, 1> rhs = Eigen::Matrix<double, 5, 1>::Zero();
        void add(double ref, double dev);
    };
    Side before_, after_;
    long count_ = 0;
};

// The deviation a level compass had before a calibration, as the fitted model predicts it: the field of a
// level turn (H, Z in the level frame F0 = level_from_sensor) seen through the fitted distortion
// (x = A h + b of `fitted`), read with `before` (identity: raw), against the true heading; "after" is
// left NaN (the fit agrees with itself; after-deviations need reference headings).
DeviationTable predicted_deviation(const Calibration& fitted, const Calibration& before, double horizontal_uT,
                                   double vertical_uT, const Mat3& level_from_sensor);

// The deviation card of a level turn that is its own reference: the reference heading of each sample is
// the one `reference` (the turn's fit) gives it, tilt-compensated with the sample's gravity (sensor frame,
// down; empty: the mounting's level, one vector: fixed, else one per sample); headings are the platform's
// (mounting: sensor -> platform). "before" reads the samples through `before` (the calibration in force:
// this is the check of any calibration on a level turn), "after" through `after`. With after = reference
// (a level result) the after-card is zero by construction: a turn does not see a rotation of the whole
// card (Smith's A); only reference headings (mode heading, a heading column) do.
DeviationTable turn_deviation(std::span<const Vec3> raw_uT, std::span<const Vec3> gravity_sensor,
                              const Calibration& reference, const Calibration& before, const Calibration& after,
                              const Mat3& mounting = Mat3::Identity());

}  // namespace magcal
