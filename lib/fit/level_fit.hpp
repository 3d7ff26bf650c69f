#pragma once
// Calibration from level turns (a vehicle turning on flat ground or water), mode `level`.
//
// Model (paper eq. 8) x = A h + b, written in the level frame F0 of the turn (the sensor frame rotated by
// the levelling rotation of the mean gravity; F0 = sensor frame when the sensor is level):
//   horizontal  x_xy = A2 h_xy + a_xz·h_z + b_xy  — the horizontal components trace an ellipse (the field
//               turns on a cone). The ellipse fit (ellipse_fit.hpp, ALS with σ̂) gives the centre c and the
//               2×2 soft iron A2 = ((H² E)^½)⁻¹, H = Hm cos I the model's horizontal field.
//   vertical    x_z = a_zx h_x + a_zy h_y + a_zz h_z + b_z. One level turn cannot separate a_zz from b_z:
//               a_zz is the chip's gain (1 after its nominal µT scaling), a_xz = a_yz = 0, and
//               b_z = mean(x_z) − Z with Z = Hm sin I the model's vertical component.
//   several tilts (turns at different heel or on a ramp: gravity groups ≥ distinct_tilt_deg apart) make
//               the z row observable: a_zx, a_zy, a_zz, b_z by least squares on the field predicted from the
//               fitted horizontal heading and the known tilt; then b_xy = mean(x_xy − A2 h_xy − a_xz h_z).
//   previous    a previous (sphere) calibration keeps its z terms (a_xz, a_yz, a_zz, b_z); the turn
//               determines only the horizontal part, b_xy = c − a_xz·h_z.
// `determined` names the parameters that came from the data (bx, by, bz, a_xx, a_xy, a_yy, a_xz, a_yz,
// a_zz, in F0); `kept` those taken from the previous calibration; the rest were assumed.
//
// Tilt: per-sample gravity in the sensor frame (from SetAttitude, pointing down), one fixed vector, or none
// (assumed level: sensor z vertical). Without given gravity, the raw points must lie in one plane: the
// 95th percentile of their distance from the best plane, as an angle of the turn's radius, is the tilt
// variation; more than max_tilt_variation_deg (5°) gives `tilt_unknown` (fatal), which also refuses a
// tumbling sweep submitted as a level turn. Heading coverage (heading_coverage.hpp) decides poor_coverage.
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "fit/calibrator.hpp"

namespace magcal {

struct LevelFitOptions {
    std::optional<double> field_norm_uT;     // Hm of the model; with inclination_deg gives H and Z
    std::optional<double> inclination_deg;   // I of the model (positive down)
    bool gravity_given = false;              // the gravity passed came from an attitude source
    std::optional<Calibration> previous;     // a sphere calibration whose z terms are kept
    double max_tilt_variation_deg = 5.0;
    double distinct_tilt_deg = 3.0;
    std::int64_t min_samples = 100;
    std::int64_t recommended_samples = 300;
    std::optional<double> expected_noise_uT;
    std::optional<double> sensor_range_uT;
    double max_gap_reject_deg = 120.0;       // a heading gap this wide leaves the ellipse undetermined
};

struct LevelFitReport {
    CalibrationReport report;               // verdict, reasons, bias, correction, σ̂ …; coverage = heading fraction
    std::vector<std::string> determined;
    std::vector<std::string> kept;          // from the previous calibration
    std::vector<std::string> assumed;
    std::string tilt_source;                // "given" | "assumed_level"
    double tilt_variation_deg;              // out-of-plane spread as an angle (NaN when not computed)
    int tilt_groups = 0;
    double heading_max_gap_deg;
    double heading_turned_deg;
    double horizontal_field_uT;             // H used
    double vertical_field_uT;               // Z used (NaN: unknown)
    Mat3 level_from_sensor = Mat3::Identity();  // F0

    LevelFitReport();
};

// gravity_sensor: empty (level assumed), one vector (fixed tilt) or one per sample.
LevelFitReport fit_level(std::span<const Vec3> raw_uT, std::span<const Vec3> gravity_sensor,
                         const LevelFitOptions& options = {});

// Levelling rotation of a down-pointing gravity vector (as heading/frames.hpp): L·g ∥ (0, 0, 1).
Mat3 level_rotation_of(const Vec3& gravity);

}  // namespace magcal
