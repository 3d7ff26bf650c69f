#pragma once
// A Calibration in the conventions other tools use, and back. magcald's own convention is
//   h = C·(raw − b)   (column vectors, µT, C = A⁻¹ symmetric; lib/model/calibration.hpp).
// Each exported text states its convention in comments, so a reader never has to guess.
//   MATLAB magcal:  C = (D − b)·A      D: N×3 raw rows [µT], b: 1×3 [µT], A: 3×3, expmfs [µT]
//   ArduPilot:      h_mG = M·(raw_mG + COMPASS_OFS)   offsets *added*, milligauss, M symmetric
//                   M = [DIA.x ODI.x ODI.y; ODI.x DIA.y ODI.z; ODI.y ODI.z DIA.z]
//   PX4:            h_G = S·(raw_G − CAL_MAGn_OFF)    offsets subtracted, gauss, S symmetric
//                   S = [XSCALE XODIAG YODIAG; XODIAG YSCALE ZODIAG; YODIAG ZODIAG ZSCALE]
// 1 µT = 10 mG = 0.01 G. The JSON form lives with magcalctl (lib/ stays free of a JSON library).
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "common/result.hpp"
#include "model/calibration.hpp"

namespace magcal {

struct SensorCalibration {
    std::string sensor;  // magcald sensor name ("" when unknown)
    Calibration calibration;
    int source_line = 0;  // the line of the file it was read from where it starts (0: not read from a file)
    // Interference from current (model/interference.hpp): k, µT per A, sensor frame; none: no load term.
    // ArduPilot's export writes it as COMPASS_MOTCT 2 and COMPASS_MOTn_* (the other formats have no place for it).
    std::optional<Vec3> interference_uT_per_A{};
};

// MATLAB magcal with row vectors: C = (D − b)·A.
struct MatlabMagcal {
    Mat3 A = Mat3::Identity();
    Eigen::RowVector3d b = Eigen::RowVector3d::Zero();  // µT
    double expmfs_uT = 0.0;
};
MatlabMagcal to_matlab_magcal(const Calibration& c);
Calibration from_matlab_magcal(const MatlabMagcal& m, double sigma_uT = 0.0);

// ArduPilot AP_Compass: offsets added, then the symmetric diag/offdiag matrix (milligauss).
struct ArduPilotCompass {
    Vec3 offsets_mG = Vec3::Zero();
    Vec3 diagonals = Vec3::Ones();
    Vec3 offdiagonals = Vec3::Zero();  // (xy, xz, yz)
    Mat3 matrix() const;
};
ArduPilotCompass to_ardupilot(const Calibration& c);
Calibration from_ardupilot(const ArduPilotCompass& a, double field_norm_uT = 0.0, double sigma_uT = 0.0);

// PX4 CAL_MAGn_*: offsets subtracted, then the symmetric scale matrix (gauss).
struct Px4Mag {
    Vec3 offset_G = Vec3::Zero();
    Vec3 scale = Vec3::Ones();
    Vec3 offdiag = Vec3::Zero();  // (XODIAG = xy, YODIAG = xz, ZODIAG = yz)
    Mat3 matrix() const;
};
Px4Mag to_px4(const Calibration& c);
Calibration from_px4(const Px4Mag& p, double field_norm_uT = 0.0, double sigma_uT = 0.0);

enum class ExportFormat { matlab, ardupilot, px4 };
std::optional<ExportFormat> parse_export_format(std::string_view name);  // "matlab" | "ardupilot" | "px4"

// Text for the tool; sensor names are written through escaped_name() (model/validate.hpp), so a name
// can never end a comment line or forge a parameter or a statement in the tool's file. Errors: "not_symmetric" (ArduPilot/PX4 hold a symmetric matrix only),
// "too_many_sensors" (ArduPilot has 3 compass slots, PX4 4), "not_finite".
Result<std::string> export_text(ExportFormat format, std::span<const SensorCalibration> calibrations);

// Reads what export_text writes (and hand-written MATLAB/param files in the same form); detects
// the format. Error code "bad_import", message "SOURCE:LINE: what" where a line is at fault.
struct ImportedCalibrations {
    ExportFormat format = ExportFormat::matlab;
    std::vector<SensorCalibration> calibrations;
};
Result<ImportedCalibrations> import_text(std::string_view text, std::string_view source = "<input>");

}  // namespace magcal
