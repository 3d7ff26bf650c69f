// `magcalctl calibrate --level` and `calibrate --heading DEG [--heading DEG ...]`: the calibration modes for
// platforms that cannot tumble (StartCalibrationWithOptions). Instead of the sphere bar each sensor shows
// its heading circle: 36 cells of 10° ('#' seen, '.' still missing), the degrees turned and the widest gap.
// --heading prompts "hold at 090°, press Enter" for every heading, records each hold with NextHeading and
// ends with AcceptCalibration (which fits the holds; a result that is not good stays pending).
// Exit codes as `calibrate`: 0 done (and accepted when asked), 1 failed / not accepted, 130 cancelled.
#include <chrono>
#include <cstdio>
#include <iostream>
#include <thread>

#include <nlohmann/json.hpp>

#include "cmd_online_client.hpp"
#include "cmd_online_commands.hpp"

namespace magcald::ctl {
namespace {

using json = nlohmann::ordered_json;
using Clock = std::chrono::steady_clock;

json jnum(double v) { return std::isfinite(v) ? json(v) : json(); }

// The heading circle from the daemon's missing headings ("heading 120-180").
std::string circle(const std::vector<std::string>& missing, bool started) {
    std::string c(36, started ? '#' : '.');
    for (const auto& m : missing) {
        int a = 0, b = 0;
        if (std::sscanf(m.c_str(), "heading %d-%d", &a, &b) != 2) continue;
        for (int d = a; d != b && d < 720; d += 10) c[static_cast<std::size_t>((d / 10) % 36)] = '.';
    }
    return c;
}

std::vector<std::pair<double, double>> card(const Props& p, const std::string& key) {
    std::vector<std::pair<double, double>> out;
    auto it = p.find(key);
    if (it == p.end() || !it->second.containsValueOfType<std::vector<sdbus::Struct<double, double>>>()) return out;
    for (const auto& s : it->second.get<std::vector<sdbus::Struct<double, double>>>()) out.emplace_back(std::get<0>(s), std::get<1>(s));
    return out;
}

json sensor_result(Client& client, const std::string& s) {
    Props p = client.sensor_props(s);
    Props r;
    if (auto it = p.find("PendingResult"); it != p.end() && it->second.containsValueOfType<Props>()) r = it->second.get<Props>();
    json dev_before = json::array(), dev_after = json::array();
    for (const auto& [h, d] : card(p, "DeviationBefore")) dev_before.push_back({h, d});
    for (const auto& [h, d] : card(p, "Deviation")) dev_after.push_back({h, d});
    return {{"name", s},
            {"verdict", get_string(r, "verdict", "none")},
            {"reasons", get_strings(r, "reasons")},
            {"explanations", get_strings(r, "explanations")},
            {"bias_uT", get_doubles(r, "bias_uT")},
            {"sigma_uT", jnum(get_double(r, "sigma_uT"))},
            {"mode", get_string(p, "CalibrationMode")},
            {"determined", get_strings(p, "Determined")},
            {"deviation_before", dev_before},
            {"deviation", dev_after},
            {"deviation_coefficients", get_doubles(p, "DeviationCoefficients")},
            {"deviation_coefficients_before", get_doubles(p, "DeviationCoefficientsBefore")}};
}

void print_result(const json& r) {
    std::string bias = "-";
    if (r["bias_uT"].size() == 3) {
        char b[64];
        std::snprintf(b, sizeof b, "%7.2f %7.2f %7.2f", r["bias_uT"][0].get<double>(), r["bias_uT"][1].get<double>(),
                      r["bias_uT"][2].get<double>());
        bias = b;
    }
    std::string why, det;
    for (const auto& x : r["reasons"]) why += (why.empty() ? "" : ", ") + x.get<std::string>();
    for (const auto& x : r["determined"]) det += (det.empty() ? "" : " ") + x.get<std::string>();
    std::printf("%-8s %-8s %25s  determined: %s  %s\n", r["name"].get<std::string>().c_str(), r["verdict"].get<std::string>().c_str(),
                bias.c_str(), det.empty() ? "-" : det.c_str(), why.c_str());
    for (const auto& e : r["explanations"]) std::printf("         %s\n", e.get<std::string>().c_str());
    double worst_before = 0, worst_after = -1;
    for (const auto& e : r["deviation_before"]) worst_before = std::max(worst_before, std::abs(e[1].get<double>()));
    for (const auto& e : r["deviation"]) worst_after = std::max(worst_after, std::abs(e[1].get<double>()));
    if (!r["deviation_before"].empty())
        std::printf("         deviation before: max %.2f°%s\n", worst_before,
                    worst_after >= 0 ? (", after: max " + num(worst_after, 2) + "°").c_str() : "");
}

}  // namespace

int run_calibrate_mode(const std::vector<std::string>& requested, bool level, const std::vector<double>& headings, bool accept,
                       bool no_accept, double timeout_s, bool as_json) {
    install_interrupt_handler();
    Client client(bus_option());
    client.check_sensors(requested);
    std::vector<std::string> sensors = requested.empty() ? client.sensor_names() : requested;
    std::map<std::string, sdbus::Variant> options{{"mode", sdbus::Variant(std::string(level ? "level" : "heading"))}};
    if (timeout_s > 0) options["timeout_s"] = sdbus::Variant(static_cast<uint32_t>(std::ceil(timeout_s)));
    client.manager().StartCalibrationWithOptions(requested, options);
    const auto start = Clock::now();
    const bool tty = stdout_is_terminal() && !as_json;
    auto cancel = [&] {
        try {
            client.manager().CancelCalibration();
        } catch (const sdbus::Error&) {
        }
    };
    std::string state = "collecting";
    if (level) {
        if (!as_json)
            std::printf("calibrating %zu sensor(s) in mode level: turn the platform slowly through at least one full circle, "
                        "level or at the tilt given with SetAttitude (Ctrl-C cancels)\n", sensors.size());
        int drawn = 0;
        auto last_plain = start;
        while (true) {
            std::this_thread::sleep_for(std::chrono::milliseconds(500));
            const double elapsed = std::chrono::duration<double>(Clock::now() - start).count();
            if (interrupted()) {
                cancel();
                if (!as_json) std::printf("\ncancelled; the previous calibrations stay in force\n");
                return 130;
            }
            Props m = client.manager_props();
            state = get_string(m, "CalibrationState");
            const double progress = get_double(m, "CalibrationProgress", 0);
            if (tty) {
                if (drawn > 0) std::printf("\033[%dA", drawn);
                drawn = 0;
                std::printf("\033[2Koverall %3.0f%%  %5.0f s   heading circle 000..350 (10° cells)\n", progress * 100, elapsed);
                ++drawn;
                for (const auto& s : sensors) {
                    Props p = client.sensor_props(s);
                    const auto missing = get_strings(p, "MissingDirections");
                    const double cov = get_double(p, "Coverage", 0);
                    std::printf("\033[2K%-8s [%s] %3.0f%% of the circle  %s\n", s.c_str(), circle(missing, cov > 0).c_str(), cov * 100,
                                missing.empty() ? "" : ("gap " + missing.front()).c_str());
                    ++drawn;
                }
                std::fflush(stdout);
            } else if (!as_json && (Clock::now() - last_plain > std::chrono::seconds(5) || state != "collecting")) {
                last_plain = Clock::now();
                std::printf("%5.0f s  progress %3.0f%%\n", elapsed, progress * 100);
                std::fflush(stdout);
            }
            if (state != "collecting") break;
        }
    } else {
        for (double h : headings) {
            if (interrupted()) {
                cancel();
                return 130;
            }
            // With --json, stdout carries only the JSON: the prompts go to stderr.
            std::FILE* prompt = as_json ? stderr : stdout;
            std::fprintf(prompt, "hold at %03.0f°, press Enter ", h);
            std::fflush(prompt);
            std::string line;
            if (!std::getline(std::cin, line)) {
                cancel();
                throw CommandError{1, "input ended before every heading was held; calibration cancelled"};
            }
            for (int attempt = 0;; ++attempt) {
                try {
                    client.manager().NextHeading(h);
                    break;
                } catch (const sdbus::Error& e) {
                    if (e.getName() != dbus::error::kNotAllowed || attempt >= 10) {
                        cancel();
                        throw;
                    }
                    std::fprintf(prompt, "\n  %s\n  retrying in 1 s ", e.getMessage().c_str());
                    std::fflush(prompt);
                    std::this_thread::sleep_for(std::chrono::seconds(1));
                }
            }
            const auto done = get_doubles(client.manager_props(), "CalibrationHeadingDone");
            std::fprintf(prompt, "  recorded (%zu of %zu)\n", done.size(), headings.size());
        }
        try {
            client.manager().AcceptCalibration(std::vector<std::string>{});
            state = "accepted";
        } catch (const sdbus::Error& e) {
            state = get_string(client.manager_props(), "CalibrationState");
            if (!as_json) std::printf("not accepted: %s\n", e.getMessage().c_str());
        }
    }

    json results = json::array();
    bool all_good = true;
    if (!as_json) std::printf("\ncalibration %s: %s\n", state.c_str(), get_string(client.manager_props(), "CalibrationMessage").c_str());
    for (const auto& s : sensors) {
        json r = sensor_result(client, s);
        if (r["verdict"] != "good") all_good = false;
        if (!as_json) print_result(r);
        results.push_back(std::move(r));
    }
    int rc = 0;
    std::string outcome = state == "accepted" ? "accepted" : "pending";
    if (state != "accepted" && state != "fitted") {
        outcome = "failed";
        rc = 1;
    } else if (state == "fitted" && accept) {
        std::vector<std::string> good;
        for (const auto& r : results)
            if (r["verdict"] == "good") good.push_back(r["name"].get<std::string>());
        try {
            if (good.empty()) throw CommandError{1, "no sensor has a good result"};
            client.manager().AcceptCalibration(good);
            outcome = "accepted " + std::to_string(good.size()) + " of " + std::to_string(sensors.size()) + " sensor(s)";
            if (good.size() != sensors.size()) rc = 1;
        } catch (const sdbus::Error& e) {
            outcome = "not accepted: " + e.getMessage();
            rc = 1;
        } catch (const CommandError& e) {
            outcome = "not accepted: " + e.message;
            rc = 1;
        }
    } else if (state == "fitted" && !level) {
        rc = 1;   // heading mode ends with AcceptCalibration: a result left pending was not good
    }
    if (as_json) {
        std::cout << json{{"state", state}, {"mode", level ? "level" : "heading"}, {"outcome", outcome}, {"sensors", results}}.dump(2) << "\n";
    } else {
        std::printf("\nresult: %s\n", outcome.c_str());
        if (outcome == "pending" && !no_accept)
            std::printf("apply with `magcalctl accept`%s\n", all_good ? "" : " (poor results need --force)");
    }
    return rc;
}

}  // namespace magcald::ctl
