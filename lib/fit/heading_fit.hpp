#pragma once
// Calibration from known headings, mode `heading` (a vehicle held still at headings taken from a GNSS
// course, a sighting or a berth; ArduPilot's "large vehicle" calibration).
//
// Expected field at a held heading: h_platform = Lᵀ·Rz(ψ)ᵀ·f_ned (frames.hpp: attitude = Rz(ψ)·L, L the
// levelling rotation of gravity), then h_sensor = mountingᵀ·h_platform. With the current calibration
// (A, b) the model is x = A h + b (paper eq. 8), so
//   one heading (or headings close together): b = mean_raw − A·h_expected (the bias only);
//   two headings far apart (≥ far_apart_deg): the horizontal block of A is a free scale s·I and
//               [s, b_x, b_y] come from least squares over the horizontal rows, in the level frame F0;
//   three or more, far apart: the symmetric 2×2 horizontal block [a_xx, a_xy, a_yy] and b_xy likewise.
//   b_z always = mean(x_z − A_z·h) over the headings (the vertical gain and cross terms are kept).
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "fit/calibrator.hpp"

namespace magcal {

struct HeadingObservation {
    double heading_deg = 0.0;             // the given heading (the yaw ψ of frames.hpp)
    Vec3 mean_raw_uT = Vec3::Zero();      // mean of the raw samples while held
    Vec3 expected_uT = Vec3::Zero();      // the model field in the sensor frame at that attitude
    Vec3 gravity_sensor = Vec3::UnitZ();  // down, sensor frame
    std::int64_t samples = 0;
    double scatter_uT = 0.0;              // per-axis standard deviation of the raw samples
};

struct HeadingFitOptions {
    std::optional<Calibration> current;   // the calibration in force (identity when none)
    double far_apart_deg = 60.0;
    std::int64_t min_samples_per_heading = 10;
    std::optional<double> sensor_range_uT;
};

struct HeadingFitReport {
    CalibrationReport report;
    std::vector<std::string> determined;
    std::vector<std::string> kept;        // from the current calibration
    double heading_spread_deg = 0.0;      // the widest angle between two given headings
};

HeadingFitReport fit_heading(std::span<const HeadingObservation> obs, const HeadingFitOptions& options = {});

// The model field seen by a sensor: mountingᵀ·Lᵀ·Rz(ψ)ᵀ·f_ned, gravity in the platform frame (down).
Vec3 expected_field_sensor(const Vec3& field_ned_uT, double heading_deg, const Vec3& gravity_platform,
                           const Mat3& mounting);

}  // namespace magcal
