#pragma once
// magcalctl's subcommands. Each cmd_*.cpp defines one register function that adds its subcommand to
// the app; main.cpp calls every function in kCommands, so adding a subcommand is one line below
// (plus its cmd_*.cpp, which the CMakeLists globs).
//
// Conventions every subcommand keeps:
//   - it runs from its CLI11 callback; errors are ONE line on stderr ("magcalctl NAME: what"),
//   - a non-zero exit code is thrown as CLI::RuntimeError(code): main returns it and prints nothing more,
//   - --json prints one JSON object on stdout for scripts; --help comes from CLI11.
//   - exit codes: 0 success, 1 error (bad file, bad arguments, daemon unreachable), 2 usage (CLI11),
//     3 a calibration that was computed but rejected (fit).
#include <string>

namespace CLI {
class App;
}

namespace magcald {

// Options given before the subcommand, shared by all (online commands read bus).
struct GlobalOptions {
    std::string bus = "system";  // system | session | a D-Bus address ("unix:path=/run/x")
};
GlobalOptions& global_options();

using RegisterCommand = void (*)(CLI::App&);

// Offline (this file's owner, "ctl").
void register_fit_command(CLI::App& app);     // cmd_fit.cpp
void register_export_command(CLI::App& app);  // cmd_export_format.cpp
void register_import_command(CLI::App& app);  // cmd_export_format.cpp
void register_report_command(CLI::App& app);  // cmd_report.cpp
// Offline, geo: cmd_field.cpp.
void register_field_command(CLI::App& app);
// Online (D-Bus), app: declare each cmd_online_*.cpp register function here and list it below.
void register_online_commands(CLI::App& app);  // cmd_online_register.cpp: status, watch, calibrate, ...

inline constexpr RegisterCommand kCommands[] = {
    register_fit_command,
    register_field_command,
    register_export_command,
    register_import_command,
    register_report_command,
    register_online_commands,
};

}  // namespace magcald
