// magcald: calibrates magnetometers and serves calibrated vectors and headings on D-Bus.
//   magcald [--config DIR] [--check-config]
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <memory>

#include <CLI/CLI.hpp>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include "config.hpp"
#include "event_loop.hpp"

namespace {

// Logs go to stderr; under systemd (JOURNAL_STREAM set) journald adds its own timestamps.
void setup_logging() {
    auto sink = std::make_shared<spdlog::sinks::stderr_color_sink_mt>();
    auto logger = std::make_shared<spdlog::logger>("magcald", sink);
    if (std::getenv("JOURNAL_STREAM"))
        logger->set_pattern("<%l> %v");
    else
        logger->set_pattern("%Y-%m-%d %H:%M:%S.%e %^%l%$ %v");
    spdlog::set_default_logger(logger);
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{"magcald — magnetometer calibration daemon (D-Bus name org.magcald.Magcald1)"};
    std::string config_dir = "/etc/magcald";
    bool check_only = false;
    app.add_option("--config", config_dir, "configuration directory holding magcald.conf and sensors.d/")
        ->capture_default_str();
    app.add_flag("--check-config", check_only, "validate the configuration, print every problem, and exit");
    app.set_version_flag("--version", MAGCALD_VERSION);
    CLI11_PARSE(app, argc, argv);

    if (check_only) {
        auto messages = magcald::check_config(config_dir);
        for (const auto& m : messages) std::cerr << m << '\n';
        if (!messages.empty()) {
            std::cerr << "magcald: configuration in " << config_dir << " is invalid (" << messages.size()
                      << (messages.size() == 1 ? " problem)\n" : " problems)\n");
            return 1;
        }
        auto load = magcald::load_config(config_dir);
        std::cout << "magcald: configuration in " << config_dir << " is valid (" << load.config.sensors.size()
                  << " sensors)\n";
        return 0;
    }

    magcald::block_loop_signals();   // before any thread exists, so only the loop's signalfd sees them
    setup_logging();
    magcald::ConfigLoad load = magcald::load_config(config_dir);
    if (!load.ok()) {
        for (const auto& m : load.errors) spdlog::critical("{}", m.to_string());
        spdlog::critical("magcald: configuration in {} is invalid; not starting", config_dir);
        return 1;
    }
    magcald::LoopOptions options;
    options.config_dir = config_dir;
    return magcald::run_daemon(std::move(load.config), options);
}
