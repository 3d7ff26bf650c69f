// The daemon side of `magcalctl report SENSOR...|--all` (cmd_report.cpp): per sensor, the raw samples of the
// last sweep (Sensor1.GetSweepSamples) and the calibration in force (Bias, Correction, Sigma; Manager1
// FieldNorm), or the sweep's pending result (PendingResult) when none was accepted.
#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include "cmd_online_client.hpp"
#include "cmd_online_commands.hpp"
#include "cmd_report.hpp"

namespace magcald::ctl {
namespace {

using Reports = std::vector<magcal::report::SensorReport>;

bool calibration_from(const std::vector<double>& bias, const std::vector<double>& corr, magcal::Calibration& out) {
    if (bias.size() != 3 || corr.size() != 9) return false;
    out.bias_uT = magcal::Vec3(bias[0], bias[1], bias[2]);
    for (int i = 0; i < 9; ++i) out.correction(i / 3, i % 3) = corr[static_cast<std::size_t>(i)];
    return out.bias_uT.allFinite() && out.correction.allFinite();
}

std::vector<double> doubles_of(const Props& p, const std::string& key) {
    auto it = p.find(key);
    if (it == p.end()) return {};
    try {
        return it->second.get<std::vector<double>>();
    } catch (const sdbus::Error&) {
        return {};
    }
}

// Sensor1's deviation card (Deviation, DeviationBefore, their coefficients); none when both are empty.
std::optional<magcal::DeviationTable> deviation_of(const Props& p) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    magcal::DeviationTable t;
    t.before_deg.fill(nan);
    t.after_deg.fill(nan);
    t.max_before_deg = t.max_after_deg = nan;
    bool any = false;
    for (int which = 0; which < 2; ++which) {
        auto it = p.find(which == 0 ? "DeviationBefore" : "Deviation");
        if (it == p.end() || !it->second.containsValueOfType<std::vector<sdbus::Struct<double, double>>>()) continue;
        for (const auto& e : it->second.get<std::vector<sdbus::Struct<double, double>>>()) {
            const long i = std::lround(std::get<0>(e) / 15.0);
            if (i < 0 || i >= magcal::kDeviationBins || !std::isfinite(std::get<1>(e))) continue;
            (which == 0 ? t.before_deg : t.after_deg)[std::size_t(i)] = std::get<1>(e);
            double& m = which == 0 ? t.max_before_deg : t.max_after_deg;
            if (!(std::abs(std::get<1>(e)) <= m)) m = std::abs(std::get<1>(e));
            any = true;
        }
    }
    for (int i = 0; i < magcal::kDeviationBins; ++i) t.heading_deg[std::size_t(i)] = 15.0 * i;
    for (int which = 0; which < 2; ++which) {
        const auto c = doubles_of(p, which == 0 ? "DeviationCoefficientsBefore" : "DeviationCoefficients");
        auto& out = which == 0 ? t.before_coefficients : t.after_coefficients;
        out.abcde.fill(nan);
        if (c.size() == 5) std::copy(c.begin(), c.end(), out.abcde.begin());
    }
    return any ? std::optional<magcal::DeviationTable>(t) : std::nullopt;
}

magcal::Result<Reports> reports_from_daemon(const std::vector<std::string>& wanted, bool all) {
    try {
        Client client(bus_option());
        client.check_sensors(wanted);
        const std::vector<std::string> names = all ? client.sensor_names() : wanted;
        const double field_norm = get_double(client.manager_props(), "FieldNorm", 0.0);
        Reports out;
        std::string missing;
        for (const auto& n : names) {
            std::vector<sdbus::Struct<double, double, double, double>> samples;
            try {
                samples = client.sensor(n).GetSweepSamples();
            } catch (const sdbus::Error& e) {
                if (e.getName() != magcald::dbus::error::kNotRunning) throw;
            }
            if (samples.empty()) {
                missing += (missing.empty() ? "" : ", ") + n;
                continue;
            }
            magcal::report::SensorReport r;
            r.name = n;
            r.raw_uT.reserve(samples.size());
            for (const auto& s : samples) r.raw_uT.emplace_back(std::get<1>(s), std::get<2>(s), std::get<3>(s));
            const Props p = client.sensor_props(n);
            const bool calibrated = std::isfinite(get_double(p, "CalibrationAge"));
            std::string origin = "the calibration in force";
            if (!(calibrated && calibration_from(get_doubles(p, "Bias"), get_doubles(p, "Correction"), r.calibration))) {
                // Not accepted (yet): the sweep's own result.
                Props pending;
                if (auto it = p.find("PendingResult"); it != p.end()) {
                    try {
                        pending = it->second.get<Props>();
                    } catch (const sdbus::Error&) {
                    }
                }
                if (!calibration_from(doubles_of(pending, "bias_uT"), doubles_of(pending, "correction"), r.calibration))
                    r.calibration = magcal::Calibration::identity();
                origin = "the sweep's result (not accepted)";
            }
            r.calibration.field_norm_uT = std::isfinite(field_norm) ? field_norm : 0.0;
            const double sigma = get_double(p, "Sigma", 0.0);
            r.calibration.sigma_uT = std::isfinite(sigma) ? sigma : 0.0;
            r.field_norm_uT = r.calibration.field_norm_uT;
            r.verdict = get_string(p, "Verdict");
            r.reasons = get_strings(p, "Reasons");
            r.facts.push_back({"samples", std::to_string(r.raw_uT.size()) + " raw samples of the last sweep (magcald)"});
            r.facts.push_back({"calibration", origin});
            r.facts.push_back({"device", get_string(p, "Device")});
            r.deviation = deviation_of(p);
            if (r.deviation) r.deviation_note = "Mode " + get_string(p, "CalibrationMode") + " (magcald's Deviation and DeviationBefore).";
            out.push_back(std::move(r));
        }
        if (!all && !missing.empty())
            return magcal::Result<Reports>::fail("no_samples", missing + ": no samples: no finished sweep of this daemon run included it "
                                                                         "(run `magcalctl calibrate` first, or use --from FILE.csv)");
        if (out.empty())
            return magcal::Result<Reports>::fail("no_samples",
                                                 "no sensor has samples of a finished sweep in this daemon run "
                                                 "(run `magcalctl calibrate` first, or use --from FILE.csv)");
        return out;
    } catch (const CommandError& e) {
        return magcal::Result<Reports>::fail("daemon", e.message);
    } catch (const sdbus::Error& e) {
        return magcal::Result<Reports>::fail("daemon", e.getMessage() + " [" + e.getName() + "]");
    }
}

}  // namespace

void register_online_report(CLI::App&) { set_report_daemon_source(reports_from_daemon); }

}  // namespace magcald::ctl
