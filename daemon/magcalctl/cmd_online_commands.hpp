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
void register_online_manage(CLI::App& app);      // accept, cancel, reset, history, rollback
void register_online_transfer(CLI::App& app);    // export, import
void register_online_report(CLI::App& app);      // report SENSOR...|--all

}  // namespace magcald::ctl
