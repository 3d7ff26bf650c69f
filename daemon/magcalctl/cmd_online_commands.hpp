#pragma once
// Registration of magcalctl's online (D-Bus client) subcommands, one file cmd_online_<name>.cpp each.
namespace CLI {
class App;
}

namespace magcald::ctl {

void register_online_status(CLI::App& app);
void register_online_watch(CLI::App& app);       // watch, record
void register_online_calibrate(CLI::App& app);
void register_online_manage(CLI::App& app);      // accept, cancel, reset, history, rollback
void register_online_transfer(CLI::App& app);    // export, import
void register_online_report(CLI::App& app);      // report SENSOR...|--all

}  // namespace magcald::ctl
