// The daemon side of `magcalctl export` and `import` (cmd_export_format.cpp): without --from, the calibrations
// in force are read from magcald over D-Bus (Sensor1 Bias, Correction, Sigma, Interference; Manager1 FieldNorm); import
// hands calibrations over with Manager1.ImportCalibration.
#include <algorithm>
#include <cmath>

#include "cmd_export_format.hpp"
#include "cmd_online_client.hpp"
#include "cmd_online_commands.hpp"

namespace magcald::ctl {
namespace {

magcal::Result<std::vector<magcal::SensorCalibration>> calibrations_from_daemon(const std::vector<std::string>& wanted) {
    try {
        Client client(bus_option());
        client.check_sensors(wanted);
        std::vector<std::string> names = wanted.empty() ? client.sensor_names() : wanted;
        double field_norm = get_double(client.manager_props(), "FieldNorm", 0.0);
        std::vector<magcal::SensorCalibration> out;
        std::string uncalibrated;
        for (const auto& n : names) {
            Props p = client.sensor_props(n);
            auto bias = get_doubles(p, "Bias");
            auto corr = get_doubles(p, "Correction");
            bool calibrated = std::isfinite(get_double(p, "CalibrationAge"));
            if (!calibrated || bias.size() != 3 || corr.size() != 9) {
                uncalibrated += (uncalibrated.empty() ? "" : ", ") + n;
                continue;
            }
            magcal::SensorCalibration c;
            c.sensor = n;
            c.calibration.bias_uT = magcal::Vec3(bias[0], bias[1], bias[2]);
            for (int i = 0; i < 9; ++i) c.calibration.correction(i / 3, i % 3) = corr[static_cast<std::size_t>(i)];
            c.calibration.field_norm_uT = std::isfinite(field_norm) ? field_norm : 0.0;
            double sigma = get_double(p, "Sigma", 0.0);
            c.calibration.sigma_uT = std::isfinite(sigma) ? sigma : 0.0;
            // Sensor1.Interference: NaN×3 (or absent, an older daemon) when the calibration has no load term.
            if (auto k = get_doubles(p, "Interference"); k.size() == 3 && std::isfinite(k[0]) && std::isfinite(k[1]) && std::isfinite(k[2]))
                c.interference_uT_per_A = magcal::Vec3(k[0], k[1], k[2]);
            out.push_back(c);
        }
        if (!wanted.empty() && !uncalibrated.empty())
            return magcal::Result<std::vector<magcal::SensorCalibration>>::fail(
                "uncalibrated", uncalibrated + " has no calibration in force (run `magcalctl calibrate` first)");
        if (out.empty())
            return magcal::Result<std::vector<magcal::SensorCalibration>>::fail(
                "uncalibrated", "no sensor has a calibration in force (run `magcalctl calibrate` first)");
        return out;
    } catch (const CommandError& e) {
        return magcal::Result<std::vector<magcal::SensorCalibration>>::fail("daemon", e.message);
    } catch (const sdbus::Error& e) {
        return magcal::Result<std::vector<magcal::SensorCalibration>>::fail("daemon", e.getMessage() + " [" + e.getName() + "]");
    }
}

// Every sensor is checked to exist before the first one is sent; then one ImportCalibration call each
// (the daemon judges each like a sweep result; the first refusal stops the import with its message).
magcal::Status calibrations_to_daemon(const std::vector<magcal::SensorCalibration>& cals, const std::string& source, bool force) {
    try {
        Client client(bus_option());
        std::vector<std::string> names;
        for (const auto& c : cals) names.push_back(c.sensor);
        client.check_sensors(names);
        for (const auto& c : cals) {
            std::vector<double> bias{c.calibration.bias_uT.x(), c.calibration.bias_uT.y(), c.calibration.bias_uT.z()};
            std::vector<double> corr;
            for (int i = 0; i < 9; ++i) corr.push_back(c.calibration.correction(i / 3, i % 3));
            client.manager().ImportCalibration(c.sensor, bias, corr, std::max(0.0, c.calibration.field_norm_uT),
                                               std::max(0.0, c.calibration.sigma_uT), source, force);
        }
        return {};
    } catch (const CommandError& e) {
        return magcal::Status::fail("daemon", e.message);
    } catch (const sdbus::Error& e) {
        return magcal::Status::fail("daemon", e.getMessage() + " [" + e.getName() + "]");
    }
}

}  // namespace

void register_online_transfer(CLI::App&) {
    set_export_daemon_source(calibrations_from_daemon);
    set_import_daemon_sink(calibrations_to_daemon);
}

}  // namespace magcald::ctl
