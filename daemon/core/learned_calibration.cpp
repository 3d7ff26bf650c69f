#include "learned_calibration.hpp"

namespace magcald {

magcal::MonitorCalibration monitor_calibration(const CalibrationRecord& record) {
    magcal::MonitorCalibration m;
    m.correction = record.calibration.correction;
    m.field_norm_uT = record.calibration.field_norm_uT;
    m.sigma_uT = record.calibration.sigma_uT;
    if (record.covariance) m.bias_covariance_uT2 = record.covariance->bottomRightCorner<3, 3>();
    return m;
}

CalibrationRecord learned_record(const CalibrationRecord& in_force, const magcal::LearnedHardIron& learned) {
    CalibrationRecord rec = in_force;
    rec.calibration.bias_uT = in_force.calibration.bias_uT + learned.drift_uT;
    Provenance& p = rec.provenance;
    p.origin = "learned";
    p.import_source.clear();
    p.sigma_uT = rec.calibration.sigma_uT;
    p.forced = false;
    if (rec.covariance) {
        // The soft-iron block stays the sweep's; the bias is now the window's estimate, uncorrelated with it.
        rec.covariance->topRightCorner<6, 3>().setZero();
        rec.covariance->bottomLeftCorner<3, 6>().setZero();
        rec.covariance->bottomRightCorner<3, 3>() = learned.covariance_uT2;
    }
    return rec;
}

}  // namespace magcald
