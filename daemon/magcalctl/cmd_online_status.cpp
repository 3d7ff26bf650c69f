// `magcalctl status [--json]`: the daemon, its location and reference field, the array heading, and
// each sensor's state, health (and its disagreement with the others), verdict, σ̂ and the age of its
// calibration; under the table, the config line of a sensor whose mounting the last sweep found wrong.
#include <cmath>
#include <cstdio>
#include <iostream>

#include <nlohmann/json.hpp>

#include "cmd_online_client.hpp"
#include "cmd_online_commands.hpp"
#include "mounting_text.hpp"

namespace magcald::ctl {
namespace {

std::string age_text(double s) {
    if (!std::isfinite(s)) return "-";
    char buf[32];
    if (s < 3600)
        std::snprintf(buf, sizeof buf, "%dm", static_cast<int>(s / 60));
    else if (s < 86400 * 2)
        std::snprintf(buf, sizeof buf, "%dh%02dm", static_cast<int>(s / 3600), static_cast<int>(s / 60) % 60);
    else
        std::snprintf(buf, sizeof buf, "%dd", static_cast<int>(s / 86400));
    return buf;
}

nlohmann::ordered_json jnum(double v) { return std::isfinite(v) ? nlohmann::ordered_json(v) : nlohmann::ordered_json(); }

// A vector property as JSON numbers, null for NaN; [] from an older daemon without it.
nlohmann::ordered_json jvec(const std::vector<double>& v) {
    nlohmann::ordered_json a = nlohmann::ordered_json::array();
    for (double x : v) a.push_back(jnum(x));
    return a;
}
bool finite3(const std::vector<double>& v) { return v.size() == 3 && std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]); }

// Sensor1.Disagreement: [angle °, length µT], NaN (or absent, from an older daemon) when unknown.
double disagreement(const Props& s, std::size_t i) {
    const auto d = get_doubles(s, "Disagreement");
    return i < d.size() ? d[i] : std::nan("");
}
// Sensor1.Health, "-" when an older daemon has none.
std::string health(const Props& s) {
    std::string h = get_string(s, "Health");
    return h.empty() ? "-" : h;
}
// "2.1° +25.3µT", or "-" when unknown; padded to `width` columns (° and µ are two bytes, one column).
std::string disagreement_text(const Props& s, int width) {
    const double a = disagreement(s, 0), l = disagreement(s, 1);
    std::string t = "-";
    if (std::isfinite(a) && std::isfinite(l)) {
        char buf[48];
        std::snprintf(buf, sizeof buf, "%.1f° %+.1fµT", a, l);
        t = buf;
        width += 2;
    }
    if (static_cast<int>(t.size()) < width) t.append(static_cast<std::size_t>(width) - t.size(), ' ');
    return t;
}

int run_status(bool json) {
    Client client(bus_option());
    Props m = client.manager_props();
    auto names = client.sensor_names();
    std::vector<Props> sensors;
    for (const auto& n : names) sensors.push_back(client.sensor_props(n));
    auto loc = get_triple(m, "Location");

    if (json) {
        nlohmann::ordered_json j;
        j["version"] = get_string(m, "Version");
        j["bus"] = bus_option();
        j["location"] = std::isfinite(loc[0]) ? nlohmann::ordered_json{{"lat_deg", loc[0]}, {"lon_deg", loc[1]}, {"alt_m", loc[2]}}
                                              : nlohmann::ordered_json();
        j["field_norm_uT"] = jnum(get_double(m, "FieldNorm"));
        j["field_norm_source"] = get_string(m, "FieldNormSource");
        j["declination_deg"] = jnum(get_double(m, "Declination"));
        j["inclination_deg"] = jnum(get_double(m, "Inclination"));
        j["field_warning"] = get_string(m, "FieldWarning");
        j["calibration_state"] = get_string(m, "CalibrationState");
        j["calibration_progress"] = jnum(get_double(m, "CalibrationProgress"));
        j["heading_deg"] = jnum(get_double(m, "Heading"));
        j["true_heading_deg"] = jnum(get_double(m, "TrueHeading"));
        j["heading_accuracy_deg"] = jnum(get_double(m, "HeadingAccuracy"));
        j["disturbance"] = get_string(m, "Disturbance");
        j["stream_clients"] = get_u64(m, "StreamClients");
        j["sensors"] = nlohmann::ordered_json::array();
        for (std::size_t i = 0; i < names.size(); ++i) {
            const Props& s = sensors[i];
            nlohmann::ordered_json e;
            e["name"] = names[i];
            e["state"] = get_string(s, "State");
            e["health"] = get_string(s, "Health");
            e["disagreement_deg"] = jnum(disagreement(s, 0));
            e["disagreement_uT"] = jnum(disagreement(s, 1));
            e["verdict"] = get_string(s, "Verdict");
            e["reasons"] = get_strings(s, "Reasons");
            e["sigma_uT"] = jnum(get_double(s, "Sigma"));
            e["calibration_age_s"] = jnum(get_double(s, "CalibrationAge"));
            e["coverage"] = jnum(get_double(s, "Coverage"));
            e["fault"] = get_string(s, "FaultReason");
            e["device"] = get_string(s, "Device");
            e["rate_hz"] = jnum(get_double(s, "RateHz"));
            e["samples"] = get_u64(s, "SampleCount");
            e["missed_deadlines"] = get_u64(s, "MissedDeadlines");
            e["bias_uT"] = get_doubles(s, "Bias");
            e["correction"] = get_doubles(s, "Correction");
            e["drift_uT"] = jvec(get_doubles(s, "Drift"));
            e["learned_bias_uT"] = jvec(get_doubles(s, "LearnedBias"));
            e["mounting_suspect"] = jvec(get_doubles(s, "MountingSuspect"));
            const std::string line = mounting_suspect_line(get_doubles(s, "MountingSuspect"));
            e["mounting_line"] = line.empty() ? nlohmann::ordered_json() : nlohmann::ordered_json(line);

            e["temperature_c"] = jnum(get_double(s, "Temperature"));   // null: no thermometer (or an older daemon)
            e["temperature_coefficients_uT_per_C"] = jvec(get_doubles(s, "TemperatureCoefficients"));

            e["interference_uT_per_A"] = jvec(get_doubles(s, "Interference"));
            j["sensors"].push_back(e);
        }
        std::cout << j.dump(2) << "\n";
        return 0;
    }

    std::printf("magcald %s on the %s bus: %zu sensors, calibration %s\n", get_string(m, "Version").c_str(),
                bus_option().c_str(), names.size(), get_string(m, "CalibrationState").c_str());
    if (std::isfinite(loc[0]))
        std::printf("location: %.5f°, %.5f°, %.0f m\n", loc[0], loc[1], loc[2]);
    else
        std::printf("location: not configured (%s)\n", get_string(m, "FieldNormSource") == "config"
                                                             ? "field norm from config"
                                                             : "no field norm: each fit estimates it");
    std::printf("field:    %s µT (%s), declination %s°, inclination %s°\n", num(get_double(m, "FieldNorm")).c_str(),
                get_string(m, "FieldNormSource").c_str(), num(get_double(m, "Declination")).c_str(),
                num(get_double(m, "Inclination")).c_str());
    if (auto w = get_string(m, "FieldWarning"); !w.empty()) std::printf("warning:  %s\n", w.c_str());
    std::printf("heading:  %s° magnetic, %s° true, ±%s° (1σ), disturbance %s\n", num(get_double(m, "Heading"), 1).c_str(),
                num(get_double(m, "TrueHeading"), 1).c_str(), num(get_double(m, "HeadingAccuracy"), 2).c_str(),
                get_string(m, "Disturbance").c_str());
    std::printf("\n%-8s %-13s %-13s %-15s %-9s %9s %8s  %s\n", "sensor", "state", "health", "disagreement", "verdict", "sigma_uT",
                "age", "device / problem");
    for (std::size_t i = 0; i < names.size(); ++i) {
        const Props& s = sensors[i];
        std::string detail = get_string(s, "FaultReason");
        if (detail.empty()) detail = get_string(s, "Device");
        std::printf("%-8s %-13s %-13s %s %-9s %9s %8s  %s\n", names[i].c_str(), get_string(s, "State").c_str(),
                    health(s).c_str(), disagreement_text(s, 15).c_str(),
                    get_string(s, "Verdict").empty() ? "-" : get_string(s, "Verdict").c_str(),
                    num(get_double(s, "Sigma"), 3).c_str(), age_text(get_double(s, "CalibrationAge")).c_str(),
                    detail.c_str());
    }
    // The in-use monitor, for the sensors it has something to say about.
    for (std::size_t i = 0; i < names.size(); ++i) {
        const auto d = get_doubles(sensors[i], "Drift"), l = get_doubles(sensors[i], "LearnedBias");
        if (!finite3(d) && !finite3(l)) continue;
        std::printf("%-8s drift [%+.2f, %+.2f, %+.2f] µT", names[i].c_str(), finite3(d) ? d[0] : NAN, finite3(d) ? d[1] : NAN,
                    finite3(d) ? d[2] : NAN);
        if (finite3(l)) std::printf(", learned bias [%.2f, %.2f, %.2f] µT (magcalctl accept-learned %s)", l[0], l[1], l[2], names[i].c_str());
        std::printf("\n");
    }
    // Sensor1.MountingSuspect: the line its config file should have.
    for (std::size_t i = 0; i < names.size(); ++i)
        if (const std::string line = mounting_suspect_line(get_doubles(sensors[i], "MountingSuspect")); !line.empty())
            std::printf("%s\n", mounting_suspect_advice(names[i], line).c_str());

    // Interference from current: the load term of the calibration in force (mode interference).
    for (std::size_t i = 0; i < names.size(); ++i)
        if (const auto k = get_doubles(sensors[i], "Interference"); finite3(k))
            std::printf("%-8s interference [%+.4f, %+.4f, %+.4f] µT per A of SetLoad\n", names[i].c_str(), k[0], k[1], k[2]);
    return 0;
}

}  // namespace

void status_command(bool json) { exit_with(run_online("status", [&] { return run_status(json); })); }

}  // namespace magcald::ctl
