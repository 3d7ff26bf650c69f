// Registers every online (D-Bus) subcommand of magcalctl: status, watch, record, calibrate, accept,
// cancel, reset, history, rollback, and the daemon source of export.
#include "cmd_online_commands.hpp"
#include "commands.hpp"

namespace magcald {

void register_online_commands(CLI::App& app) {
    ctl::register_online_status(app);
    ctl::register_online_watch(app);
    ctl::register_online_calibrate(app);
    ctl::register_online_manage(app);
    ctl::register_online_transfer(app);
}

}  // namespace magcald
