#pragma once
// Registration of magcalctl's online (D-Bus client) subcommands, one file cmd_online_<name>.cpp each.
#include <string>
#include <vector>

namespace CLI {
class App;
}

namespace magcald::ctl {

void register_online_status(CLI::App& app);
void register_online_watch(CLI::App& app);       // watch, record
void register_online_calibrate(CLI::App& app);
// cmd_online_calibrate_modes.cpp: calibrate --level / --heading.
int run_calibrate_mode(const std::vector<std::string>& sensors, bool level, const std::vector<double>& headings, bool accept,
                       bool no_accept, double timeout_s, bool as_json);
// cmd_online_calibrate_interference.cpp: calibrate --interference.
int run_calibrate_interference(const std::vector<std::string>& sensors, bool accept, bool no_accept, double timeout_s, bool as_json);
// The bodies of status, watch, record and calibrate, run from the callbacks register_online_status,
// _watch and _calibrate (cmd_online_register.cpp) set; each exits with its code (exit_with).
void status_command(bool json);                                                       // cmd_online_status.cpp
void watch_command(double rate_hz, double seconds, bool as_json);                     // cmd_online_watch.cpp
void record_command(const std::vector<std::string>& sensors, double seconds, const std::string& out, bool as_json);
void calibrate_command(const std::vector<std::string>& sensors, bool accept, bool no_accept, double timeout_s, bool as_json,
                       bool level, const std::vector<double>& headings, bool interference);  // cmd_online_calibrate.cpp
void register_online_manage(CLI::App& app);      // accept, cancel, reset, history, rollback
void register_online_transfer(CLI::App& app);    // export, import
void register_online_report(CLI::App& app);      // report SENSOR...|--all

}  // namespace magcald::ctl
