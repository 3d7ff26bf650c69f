// `magcalctl calibrate --interference`: mode interference (StartCalibrationWithOptions {"mode": "interference"}).
// The platform stays still (or turns slowly) while the load changes; whoever knows the current tells magcald
// with Manager1.SetLoad (this command does not: it only starts, shows progress and ends). Each sensor shows
// its progress and what is still missing ("load change"); the sweep ends by itself, or with Enter
// (AcceptCalibration: ends it and stores the good results; not with --no-accept), then the table of
// Interference (µT per A, sensor frame). Exit codes as `calibrate`: 0 done (and accepted when asked),
// 1 failed / not accepted, 130 cancelled.
#include <poll.h>
#include <unistd.h>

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

json interference_result(Client& client, const std::string& s) {
    Props p = client.sensor_props(s);
    Props r;
    if (auto it = p.find("PendingResult"); it != p.end() && it->second.containsValueOfType<Props>()) r = it->second.get<Props>();
    json k = json::array();
    for (double x : get_doubles(p, "Interference")) k.push_back(std::isfinite(x) ? json(x) : json());
    return {{"name", s},
            {"verdict", get_string(r, "verdict", "none")},
            {"reasons", get_strings(r, "reasons")},
            {"explanations", get_strings(r, "explanations")},
            {"interference_uT_per_A", k}};
}

// Enter on a terminal (or a line on stdin) ends the collecting; never blocks.
bool line_waiting() {
    pollfd p{STDIN_FILENO, POLLIN, 0};
    if (::poll(&p, 1, 0) <= 0 || !(p.revents & POLLIN)) return false;
    std::string line;
    return static_cast<bool>(std::getline(std::cin, line));
}

}  // namespace

int run_calibrate_interference(const std::vector<std::string>& requested, bool accept, bool no_accept, double timeout_s, bool as_json) {
    install_interrupt_handler();
    Client client(bus_option());
    client.check_sensors(requested);
    std::vector<std::string> sensors = requested.empty() ? client.sensor_names() : requested;
    std::map<std::string, sdbus::Variant> options{{"mode", sdbus::Variant(std::string("interference"))}};
    if (timeout_s > 0) options["timeout_s"] = sdbus::Variant(static_cast<uint32_t>(std::ceil(timeout_s)));
    client.manager().StartCalibrationWithOptions(requested, options);
    const auto start = Clock::now();
    std::FILE* info = as_json ? stderr : stdout;
    std::fprintf(info, "calibrating %zu sensor(s) in mode interference: keep the platform still, vary the load (motors, "
                       "pumps, heaters) and send each current with Manager1.SetLoad; Enter ends it, Ctrl-C cancels\n", sensors.size());
    std::string state = "collecting";
    auto last = start - std::chrono::seconds(10);
    while (true) {
        std::this_thread::sleep_for(std::chrono::milliseconds(250));
        if (interrupted()) {
            try {
                client.manager().CancelCalibration();
            } catch (const sdbus::Error&) {
            }
            std::fprintf(info, "\ncancelled; the previous calibrations stay in force\n");
            return 130;
        }
        Props m = client.manager_props();
        state = get_string(m, "CalibrationState");
        if (state != "collecting") break;
        if (!no_accept && line_waiting()) {
            try {
                client.manager().AcceptCalibration(std::vector<std::string>{});   // ends it and stores the good results
            } catch (const sdbus::Error& e) {
                std::fprintf(info, "  %s\n", e.getMessage().c_str());
            }
            continue;
        }
        if (Clock::now() - last >= std::chrono::seconds(2)) {
            last = Clock::now();
            const double elapsed = std::chrono::duration<double>(Clock::now() - start).count();
            std::fprintf(info, "%5.0f s  progress %3.0f%%", elapsed, 100 * get_double(m, "CalibrationProgress", 0));
            for (const auto& s : sensors) {
                const auto missing = get_strings(client.sensor_props(s), "MissingDirections");
                if (!missing.empty()) std::fprintf(info, "  %s: %s", s.c_str(), missing.front().c_str());
            }
            std::fprintf(info, "\n");
            std::fflush(info);
        }
    }
    int rc = 0;
    std::string outcome = "pending";
    // The verdicts while the results are pending (an accepted result is no longer pending).
    json results = json::array();
    for (const auto& s : sensors) results.push_back(interference_result(client, s));
    if (state == "fitted" && !no_accept && accept) {
        try {
            client.manager().AcceptCalibration(std::vector<std::string>{});
            state = "accepted";
        } catch (const sdbus::Error& e) {
            outcome = "not accepted: " + e.getMessage();
            rc = 1;
        }
    }
    if (state == "accepted") {
        outcome = "accepted";
        for (auto& r : results) r["interference_uT_per_A"] = interference_result(client, r["name"].get<std::string>())["interference_uT_per_A"];
    } else if (state != "fitted") {
        outcome = "failed: " + get_string(client.manager_props(), "CalibrationMessage");
        rc = 1;
    }
    if (as_json) {
        std::cout << json{{"state", state}, {"mode", "interference"}, {"outcome", outcome}, {"sensors", results}}.dump(2) << "\n";
        return rc;
    }
    std::printf("\n%-8s %-8s %27s\n", "sensor", "verdict", "interference uT/A (x y z)");
    for (const auto& r : results) {
        std::string k = "-";
        if (r["interference_uT_per_A"].size() == 3 && !r["interference_uT_per_A"][0].is_null()) {
            char b[80];
            std::snprintf(b, sizeof b, "%8.4f %8.4f %8.4f", r["interference_uT_per_A"][0].get<double>(),
                          r["interference_uT_per_A"][1].get<double>(), r["interference_uT_per_A"][2].get<double>());
            k = b;
        }
        std::printf("%-8s %-8s %27s\n", r["name"].get<std::string>().c_str(), r["verdict"].get<std::string>().c_str(), k.c_str());
        for (const auto& e : r["explanations"]) std::printf("         %s\n", e.get<std::string>().c_str());
    }
    std::printf("\nresult: %s\n", outcome.c_str());
    if (outcome == "pending" && !no_accept) std::printf("apply with `magcalctl accept` (poor results need --force)\n");
    return rc;
}

}  // namespace magcald::ctl
