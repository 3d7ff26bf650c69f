// magcalctl: the command line of magcald. Offline subcommands (fit, field, export/import of files,
// report from a CSV) work without the daemon; the online ones talk to it over D-Bus.
#include <CLI/CLI.hpp>

#include <exception>
#include <iostream>

#include "commands.hpp"

int main(int argc, char** argv) {
    CLI::App app{"magcalctl: calibrate HMC5843 magnetometers with magcald, offline or through the daemon"};
    app.require_subcommand(1);
    app.fallthrough();  // --bus may also follow the subcommand name
    app.add_option("--bus", magcald::global_options().bus,
                   "D-Bus to reach magcald on: system (default), session, or an address such as unix:path=/tmp/bus");
    for (magcald::RegisterCommand add : magcald::kCommands) add(app);
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        // --help → 0; a command's RuntimeError(code) → code, silently; usage errors → CLI11's message, exit 2.
        const int rc = app.exit(e);
        return (rc == 0 || dynamic_cast<const CLI::RuntimeError*>(&e) != nullptr) ? rc : 2;
    } catch (const std::exception& e) {
        std::cerr << "magcalctl: " << e.what() << "\n";
        return 1;
    }
    return 0;
}
