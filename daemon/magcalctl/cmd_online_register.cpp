// Registers every online (D-Bus) subcommand of magcalctl: status, watch, record, calibrate, accept,
// cancel, reset, history, rollback, and the daemon sides of export, import and report.
#include "cmd_online_commands.hpp"
#include "commands.hpp"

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
