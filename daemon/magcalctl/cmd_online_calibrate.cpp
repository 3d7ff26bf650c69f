// `magcalctl calibrate [SENSOR...] [--accept|--no-accept] [--timeout S] [--json]`: starts a sweep, shows one
// progress bar per sensor (its sphere coverage) and the directions still missing, then a result table
// (bias, σ̂, residual, verdict and reasons, alignment angle; the config line of a mounting found wrong).
// Ctrl-C cancels the sweep.
// Exit codes: 0 done (and accepted when asked), 1 failed / timed out / not accepted, 130 cancelled by Ctrl-C.
#include <chrono>
#include <cstdio>
#include <iostream>
#include <set>
#include <thread>

#include <nlohmann/json.hpp>

#include "cmd_online_client.hpp"
#include "cmd_online_commands.hpp"
#include "mounting_text.hpp"

namespace magcald::ctl {
namespace {

using json = nlohmann::ordered_json;
using Clock = std::chrono::steady_clock;

json jnum(double v) { return std::isfinite(v) ? json(v) : json(); }

std::string bar(double fraction, int width) {
    if (!std::isfinite(fraction)) fraction = 0;
    fraction = std::clamp(fraction, 0.0, 1.0);
    int full = static_cast<int>(fraction * width + 0.5);
    return std::string(static_cast<std::size_t>(full), '#') + std::string(static_cast<std::size_t>(width - full), '.');
}

// What a person holding the platform should do about the regions the sweep still lacks (the daemon names
// them like "z axis pointing up"; the platform's z axis points down when it is level).
std::string hint(const std::set<std::string>& missing) {
    if (missing.empty()) return "";
    for (const auto& m : missing)
        if (m.find("z axis pointing up") != std::string::npos)
            return "turn the platform upside down (z axis up) and roll it slowly through every heading";
    // "x axis pointing down" -> "next: turn the platform so that its x axis points down"
    std::string region = *missing.begin();
    if (auto at = region.find(" pointing "); at != std::string::npos) region.replace(at, 10, " points ");
    return "next: turn the platform so that its " + region + " (" + std::to_string(missing.size()) +
           " direction(s) still missing)";
}

struct SensorLine {
    std::string name, state;
    double coverage = 0;
    std::vector<std::string> missing;
};

int run_calibrate(const std::vector<std::string>& requested, bool accept, bool no_accept, double timeout_s,
                  bool as_json) {
    install_interrupt_handler();
    Client client(bus_option());
    client.check_sensors(requested);
    std::vector<std::string> sensors = requested.empty() ? client.sensor_names() : requested;
    client.manager().StartCalibration(requested);
    const auto start = Clock::now();
    const bool tty = stdout_is_terminal() && !as_json;
    if (!as_json) std::printf("calibrating %zu sensor(s); turn the platform slowly through every orientation (Ctrl-C cancels)\n", sensors.size());

    std::string state = "collecting";
    int drawn = 0;
    auto last_plain = start;
    while (true) {
        std::this_thread::sleep_for(std::chrono::milliseconds(500));
        double elapsed = std::chrono::duration<double>(Clock::now() - start).count();
        if (interrupted()) {
            try {
                client.manager().CancelCalibration();
            } catch (const sdbus::Error&) {
            }
            if (as_json)
                std::cout << json{{"state", "cancelled"}, {"elapsed_s", elapsed}}.dump() << "\n";
            else
                std::printf("\ncancelled; the previous calibrations stay in force\n");
            return 130;
        }
        if (timeout_s > 0 && elapsed > timeout_s) {
            try {
                client.manager().CancelCalibration();
            } catch (const sdbus::Error&) {
            }
            throw CommandError{1, "no result after --timeout " + num(timeout_s, 0) + " s; sweep cancelled (cover more of the sphere, or raise --timeout)"};
        }
        Props m = client.manager_props();
        state = get_string(m, "CalibrationState");
        double progress = get_double(m, "CalibrationProgress", 0);
        std::vector<SensorLine> lines;
        std::set<std::string> missing_all;
        for (const auto& s : sensors) {
            Props p = client.sensor_props(s);
            SensorLine l{s, get_string(p, "State"), get_double(p, "Coverage", 0), get_strings(p, "MissingDirections")};
            missing_all.insert(l.missing.begin(), l.missing.end());
            lines.push_back(std::move(l));
        }
        if (as_json) {
            // progress lines only when asked for a stream of them would clutter scripts: keep JSON final only
        } else if (tty) {
            if (drawn > 0) std::printf("\033[%dA", drawn);
            drawn = 0;
            std::printf("\033[2Koverall  [%s] %3.0f%%  %5.0f s\n", bar(progress, 30).c_str(), progress * 100, elapsed);
            ++drawn;
            for (const auto& l : lines) {
                std::string miss;
                for (std::size_t i = 0; i < l.missing.size() && i < 4; ++i) miss += (i ? ", " : "") + l.missing[i];
                if (l.missing.size() > 4) miss += ", ...";
                std::printf("\033[2K%-8s [%s] %3.0f%% covered  %-11s %s%s\n", l.name.c_str(), bar(l.coverage, 20).c_str(),
                            l.coverage * 100, l.state.c_str(), miss.empty() ? "" : "missing: ", miss.c_str());
                ++drawn;
            }
            std::printf("\033[2K%s\n", hint(missing_all).c_str());
            ++drawn;
            std::fflush(stdout);
        } else if (Clock::now() - last_plain > std::chrono::seconds(5) || state != "collecting") {
            last_plain = Clock::now();
            std::printf("%5.0f s  progress %3.0f%%  %s\n", elapsed, progress * 100, hint(missing_all).c_str());
            std::fflush(stdout);
        }
        if (state != "collecting") break;
    }

    // Results of the sweep.
    json results = json::array();
    bool any_rejected = false, all_good = true;
    if (!as_json) {
        std::printf("\nsweep %s: %s\n", state.c_str(), get_string(client.manager_props(), "CalibrationMessage").c_str());
        std::printf("%-8s %-8s %25s %8s %8s %6s %8s  %s\n", "sensor", "verdict", "bias_uT (x y z)", "sigma", "rms",
                    "cover", "align°", "reasons");
    }
    for (const auto& s : sensors) {
        Props p = client.sensor_props(s);
        auto it = p.find("PendingResult");
        Props r;
        if (it != p.end() && it->second.containsValueOfType<Props>()) r = it->second.get<Props>();
        std::string verdict = get_string(r, "verdict", "none");
        auto bias = get_doubles(r, "bias_uT");
        auto reasons = get_strings(r, "reasons");
        if (verdict == "rejected" || verdict == "none") any_rejected = true;
        if (verdict != "good") all_good = false;
        const std::vector<double> suspect = get_doubles(p, "MountingSuspect");
        const std::string mounting_line = mounting_suspect_line(suspect);
        results.push_back({{"name", s},
                           {"verdict", verdict},
                           {"reasons", reasons},
                           {"explanations", get_strings(r, "explanations")},
                           {"bias_uT", bias},
                           {"correction", get_doubles(r, "correction")},
                           {"sigma_uT", jnum(get_double(r, "sigma_uT"))},
                           {"residual_rms_uT", jnum(get_double(r, "residual_rms_uT"))},
                           {"coverage", jnum(get_double(r, "coverage"))},
                           {"samples", get_int(r, "samples")},
                           {"used_samples", get_int(r, "used_samples")},
                           {"alignment_deg", jnum(get_double(r, "alignment_deg"))},
                           {"mounting_suspect", suspect},
                           {"mounting_line", mounting_line.empty() ? json() : json(mounting_line)}});
        if (!as_json) {
            char b[64] = "-";
            if (bias.size() == 3) std::snprintf(b, sizeof b, "%7.2f %7.2f %7.2f", bias[0], bias[1], bias[2]);
            std::string why;
            for (const auto& x : reasons) why += (why.empty() ? "" : ", ") + x;
            std::printf("%-8s %-8s %25s %8s %8s %5s%% %8s  %s\n", s.c_str(), verdict.c_str(), b,
                        num(get_double(r, "sigma_uT"), 3).c_str(), num(get_double(r, "residual_rms_uT"), 3).c_str(),
                        num(get_double(r, "coverage") * 100, 0).c_str(), num(get_double(r, "alignment_deg"), 2).c_str(),
                        why.c_str());
            for (const auto& e : get_strings(r, "explanations")) std::printf("         %s\n", e.c_str());
            if (!mounting_line.empty()) std::printf("         %s\n", mounting_suspect_advice(s, mounting_line).c_str());
        }
    }

    int rc = 0;
    std::string outcome;
    if (state == "accepted") {
        outcome = "accepted (auto_accept)";
    } else if (state != "fitted") {
        outcome = "failed";
        rc = 1;
    } else if (accept) {
        // Only the good results: a poor one needs `accept --force`, a rejected one is never applied.
        std::vector<std::string> good;
        for (const auto& r : results)
            if (r["verdict"] == "good") good.push_back(r["name"].get<std::string>());
        if (good.empty()) {
            outcome = "not accepted: no sensor has a good result";
            rc = 1;
        } else {
            try {
                client.manager().AcceptCalibration(good);
                outcome = "accepted " + std::to_string(good.size()) + " of " + std::to_string(sensors.size()) + " sensor(s)";
                if (good.size() != sensors.size()) rc = 1;
            } catch (const sdbus::Error& e) {
                outcome = "not accepted: " + e.getMessage();
                rc = 1;
            }
        }
    } else {
        outcome = "pending";
    }
    if (as_json) {
        std::cout << json{{"state", state},
                          {"outcome", outcome},
                          {"elapsed_s", std::chrono::duration<double>(Clock::now() - start).count()},
                          {"sensors", results}}
                         .dump(2)
                  << "\n";
    } else {
        std::printf("\nresult: %s\n", outcome.c_str());
        if (outcome == "pending" && !no_accept)
            std::printf("apply with `magcalctl accept`%s\n", all_good ? "" : " (poor results need --force; rejected ones are never applied)");
        if (any_rejected && state == "fitted") std::printf("rejected sensors keep their previous calibration\n");
    }
    return rc;
}

}  // namespace

void calibrate_command(const std::vector<std::string>& sensors, bool accept, bool no_accept, double timeout, bool as_json,
                       bool level, const std::vector<double>& headings, bool interference) {
    if (interference)
        return exit_with(run_online("calibrate", [&] {
            return run_calibrate_interference(sensors, accept, no_accept, timeout, as_json);
        }));
    if (level || !headings.empty())
        return exit_with(run_online("calibrate", [&] {
            return run_calibrate_mode(sensors, level, headings, accept, no_accept, timeout, as_json);
        }));
    exit_with(run_online("calibrate", [&] { return run_calibrate(sensors, accept, no_accept, timeout, as_json); }));
}

}  // namespace magcald::ctl
