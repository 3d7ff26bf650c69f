// Registers every online (D-Bus) subcommand of magcalctl: status, watch, record, calibrate, accept,
// cancel, reset, history, rollback, and the daemon sides of export, import and report.
// status, watch, record and calibrate are defined here, their bodies in their cmd_online_*.cpp: those
// files then compile without CLI11 (~5 s of g++ a file at -O2 -g, its validators in every TU).
#include <CLI/CLI.hpp>

#include <memory>
#include <string>
#include <vector>

#include "cmd_online_commands.hpp"
#include "commands.hpp"

namespace magcald::ctl {

void register_online_status(CLI::App& app) {
    auto* cmd = app.add_subcommand("status", "show the daemon, the field, the heading and every sensor's state");
    auto json = std::make_shared<bool>(false);
    cmd->add_flag("--json", *json, "print one JSON object");
    cmd->callback([json] { status_command(*json); });
}

void register_online_watch(CLI::App& app) {
    {
        auto* cmd = app.add_subcommand("watch", "live table of calibrated vectors and headings (claims the stream)");
        auto rate = std::make_shared<double>(2.0);
        auto seconds = std::make_shared<double>(0.0);
        auto as_json = std::make_shared<bool>(false);
        cmd->add_option("--rate", *rate, "table refreshes per second")->capture_default_str()->check(CLI::Range(0.1, 50.0));
        cmd->add_option("--seconds", *seconds, "stop after this long (default: until Ctrl-C)");
        cmd->add_flag("--json", *as_json, "one JSON object per refresh, one per line");
        cmd->callback([=] { watch_command(*rate, *seconds, *as_json); });
    }
    {
        auto* cmd = app.add_subcommand("record", "record raw samples (uT, sensor frame) to CSV for `magcalctl fit`");
        auto sensors = std::make_shared<std::vector<std::string>>();
        auto seconds = std::make_shared<double>(0.0);
        auto out = std::make_shared<std::string>();
        auto as_json = std::make_shared<bool>(false);
        cmd->add_option("sensors", *sensors, "sensors to record")->required();
        cmd->add_option("--seconds", *seconds, "how long to record")->required();
        cmd->add_option("--out", *out, "CSV file (several sensors: FILE-<sensor>.csv)")->required();
        cmd->add_flag("--json", *as_json, "print one JSON object");
        cmd->callback([=] { record_command(*sensors, *seconds, *out, *as_json); });
    }
}

void register_online_calibrate(CLI::App& app) {
    auto* cmd = app.add_subcommand("calibrate", "run a calibration sweep with live progress, then show the results");
    auto sensors = std::make_shared<std::vector<std::string>>();
    auto accept = std::make_shared<bool>(false);
    auto no_accept = std::make_shared<bool>(false);
    auto timeout = std::make_shared<double>(0.0);
    auto as_json = std::make_shared<bool>(false);
    auto level = std::make_shared<bool>(false);
    auto headings = std::make_shared<std::vector<double>>();
    cmd->add_option("sensors", *sensors, "sensors to calibrate (default: every enabled sensor)");
    auto* a = cmd->add_flag("--accept", *accept, "accept the results when the sweep is done (good ones)");
    auto* na = cmd->add_flag("--no-accept", *no_accept, "leave the results pending (`magcalctl accept` later)");
    a->excludes(na);
    cmd->add_option("--timeout", *timeout, "give up (and cancel) after this many seconds; 0 = the daemon's timeout")
        ->check(CLI::NonNegativeNumber);
    cmd->add_flag("--json", *as_json, "print one JSON object with the results at the end");
    auto* lv = cmd->add_flag("--level", *level, "mode level: full turns about the vertical (a vehicle that cannot tumble)");
    auto* hd = cmd->add_option("--heading", *headings,
                               "mode heading: hold at this heading (degrees; repeat for several), pressing Enter at each")
                   ->check(CLI::Range(-360.0, 360.0));
    lv->excludes(hd);
    auto interference = std::make_shared<bool>(false);
    auto* in = cmd->add_flag("--interference", *interference,
                             "mode interference: the field's change with the load current (SetLoad), platform still");
    in->excludes(lv);
    in->excludes(hd);
    cmd->callback([=] {
        calibrate_command(*sensors, *accept, *no_accept, *timeout, *as_json, *level, *headings, *interference);
    });
}

}  // namespace magcald::ctl

namespace magcald {

void register_online_commands(CLI::App& app) {
    ctl::register_online_status(app);
    ctl::register_online_watch(app);
    ctl::register_online_calibrate(app);
    ctl::register_online_manage(app);
    ctl::register_online_transfer(app);
    ctl::register_online_report(app);
}

}  // namespace magcald
