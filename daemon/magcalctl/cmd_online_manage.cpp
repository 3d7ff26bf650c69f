// `magcalctl accept [SENSOR...] [--force]`, `cancel`, `reset SENSOR`, `history SENSOR`,
// `rollback SENSOR [N]`: the calibration bookkeeping commands (D-Bus client).
#include <cstdio>
#include <iostream>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "cmd_online_client.hpp"
#include "cmd_online_commands.hpp"

namespace magcald::ctl {
namespace {

using json = nlohmann::ordered_json;

void print_ok(bool as_json, const json& j, const std::string& text) {
    if (as_json)
        std::cout << j.dump() << "\n";
    else
        std::cout << text << "\n";
}

// A record of the daemon's calibration file (daemon/core/store.hpp), read tolerantly.
const json* find(const json& j, std::initializer_list<const char*> path) {
    const json* cur = &j;
    for (const char* k : path) {
        if (!cur->is_object() || !cur->contains(k)) return nullptr;
        cur = &(*cur)[k];
    }
    return cur;
}
std::string str_at(const json& j, std::initializer_list<const char*> path) {
    const json* v = find(j, path);
    return v && v->is_string() ? v->get<std::string>() : "";
}
double num_at(const json& j, std::initializer_list<const char*> path) {
    const json* v = find(j, path);
    return v && v->is_number() ? v->get<double>() : std::numeric_limits<double>::quiet_NaN();
}
std::string bias_text(const json& rec) {
    const json* b = find(rec, {"bias_uT"});
    if (!b) b = find(rec, {"calibration", "bias_uT"});
    if (!b || !b->is_array() || b->size() != 3) return "-";
    char buf[96];
    std::snprintf(buf, sizeof buf, "%7.2f %7.2f %7.2f", (*b)[0].get<double>(), (*b)[1].get<double>(),
                  (*b)[2].get<double>());
    return buf;
}

void print_history_row(const std::string& label, const json& rec) {
    std::printf("%-8s %-21s %-8s %8s %8s %7s %6s  %s\n", label.c_str(), str_at(rec, {"provenance", "time_utc"}).c_str(),
                str_at(rec, {"provenance", "verdict"}).c_str(), num(num_at(rec, {"provenance", "sigma_uT"}), 3).c_str(),
                num(num_at(rec, {"provenance", "residual_rms_uT"}), 3).c_str(),
                num(num_at(rec, {"provenance", "samples"}), 0).c_str(),
                num(num_at(rec, {"provenance", "temperature_c"}), 1).c_str(),   // the key is absent without a thermometer
                bias_text(rec).c_str());
}

int run_history(const std::string& sensor, bool as_json) {
    Client client(bus_option());
    client.check_sensors({sensor});
    std::string text = client.sensor(sensor).History();
    if (as_json) {
        std::cout << text << "\n";
        return 0;
    }
    json file = json::parse(text);
    std::printf("%-8s %-21s %-8s %8s %8s %7s %6s  %s\n", "entry", "accepted (UTC)", "verdict", "sigma_uT", "rms_uT",
                "samples", "temp_C", "bias_uT (x y z)");
    if (const json* cur = find(file, {"current"}); cur && cur->is_object())
        print_history_row("current", *cur);
    else
        std::printf("%-8s (uncalibrated)\n", "current");
    if (const json* hist = find(file, {"history"}); hist && hist->is_array()) {
        int n = 1;
        for (const auto& rec : *hist) print_history_row(std::to_string(n++), rec);
        if (!hist->empty()) std::printf("\n`magcalctl rollback %s N` puts entry N back in force.\n", sensor.c_str());
    }
    return 0;
}

}  // namespace

void register_online_manage(CLI::App& app) {
    {
        auto* cmd = app.add_subcommand("accept", "apply and store the last sweep's results (good ones; --force: poor too)");
        auto sensors = std::make_shared<std::vector<std::string>>();
        auto force = std::make_shared<bool>(false);
        auto as_json = std::make_shared<bool>(false);
        cmd->add_option("sensors", *sensors, "sensors to accept (default: every sensor of the sweep)");
        cmd->add_flag("--force", *force, "also accept results with the verdict \"poor\" (never \"rejected\")");
        cmd->add_flag("--json", *as_json, "print one JSON object");
        cmd->callback([=] {
            exit_with(run_online("accept", [&] {
                Client client(bus_option());
                client.check_sensors(*sensors);
                if (*force)
                    client.manager().ForceAcceptCalibration(*sensors);
                else
                    client.manager().AcceptCalibration(*sensors);
                print_ok(*as_json, json{{"accepted", *sensors}, {"force", *force}},
                         sensors->empty() ? "accepted the sweep's results" : "accepted " + std::to_string(sensors->size()) + " sensor(s)");
                return 0;
            }));
        });
    }
    {
        auto* cmd = app.add_subcommand("accept-learned", "store the hard iron learned in use (Sensor1.LearnedBias) as the calibration");
        auto sensors = std::make_shared<std::vector<std::string>>();
        auto as_json = std::make_shared<bool>(false);
        cmd->add_option("sensors", *sensors, "sensors whose learned bias to store (default: every sensor that has one)");
        cmd->add_flag("--json", *as_json, "print one JSON object");
        cmd->callback([=] {
            exit_with(run_online("accept-learned", [&] {
                Client client(bus_option());
                client.check_sensors(*sensors);
                client.manager().AcceptLearned(*sensors);
                print_ok(*as_json, json{{"accepted_learned", *sensors}},
                         sensors->empty() ? "stored every learned bias" : "stored the learned bias of " + std::to_string(sensors->size()) + " sensor(s)");
                return 0;
            }));
        });
    }
    {
        auto* cmd = app.add_subcommand("cancel", "cancel the running calibration sweep");
        auto as_json = std::make_shared<bool>(false);
        cmd->add_flag("--json", *as_json, "print one JSON object");
        cmd->callback([=] {
            exit_with(run_online("cancel", [&] {
                Client client(bus_option());
                client.manager().CancelCalibration();
                print_ok(*as_json, json{{"cancelled", true}}, "calibration cancelled; the previous calibrations stay in force");
                return 0;
            }));
        });
    }
    {
        auto* cmd = app.add_subcommand("reset", "forget a sensor's calibration (it stays in the history)");
        auto sensor = std::make_shared<std::string>();
        auto as_json = std::make_shared<bool>(false);
        cmd->add_option("sensor", *sensor, "sensor name")->required();
        cmd->add_flag("--json", *as_json, "print one JSON object");
        cmd->callback([=] {
            exit_with(run_online("reset", [&] {
                Client client(bus_option());
                client.check_sensors({*sensor});
                client.sensor(*sensor).ResetCalibration();
                print_ok(*as_json, json{{"reset", *sensor}},
                         *sensor + " is uncalibrated now; `magcalctl rollback " + *sensor + "` restores it");
                return 0;
            }));
        });
    }
    {
        auto* cmd = app.add_subcommand("history", "list a sensor's stored calibrations, newest first");
        auto sensor = std::make_shared<std::string>();
        auto as_json = std::make_shared<bool>(false);
        cmd->add_option("sensor", *sensor, "sensor name")->required();
        cmd->add_flag("--json", *as_json, "print the daemon's calibration file (JSON)");
        cmd->callback([=] { exit_with(run_online("history", [&] { return run_history(*sensor, *as_json); })); });
    }
    {
        auto* cmd = app.add_subcommand("rollback", "put an earlier calibration of a sensor back in force");
        auto sensor = std::make_shared<std::string>();
        auto n = std::make_shared<unsigned>(1);
        auto as_json = std::make_shared<bool>(false);
        cmd->add_option("sensor", *sensor, "sensor name")->required();
        cmd->add_option("n", *n, "history entry (1 = the previous calibration; see `magcalctl history`)")
            ->capture_default_str()
            ->check(CLI::Range(1u, 1000u));
        cmd->add_flag("--json", *as_json, "print one JSON object");
        cmd->callback([=] {
            exit_with(run_online("rollback", [&] {
                Client client(bus_option());
                client.check_sensors({*sensor});
                client.sensor(*sensor).Rollback(*n);
                print_ok(*as_json, json{{"rollback", *sensor}, {"n", *n}},
                         *sensor + ": history entry " + std::to_string(*n) + " is in force again");
                return 0;
            }));
        });
    }
}

}  // namespace magcald::ctl
