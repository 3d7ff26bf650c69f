// magcald-bridge: magcald's headings for navigation software as NMEA 0183 (HDG/HDT/HDM over TCP and
// UDP) and Signal K deltas (UDP, TCP).
//   magcald-bridge [--config FILE] [--check-config]
#include <malloc.h>

#include <cstdlib>
#include <iostream>
#include <memory>

#include <CLI/CLI.hpp>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include "log/log.hpp"

#include "bridge.hpp"
#include "bridge_config.hpp"

namespace {

void setup_logging(const std::string& level) {
    auto sink = std::make_shared<spdlog::sinks::stderr_color_sink_mt>();
    auto logger = std::make_shared<spdlog::logger>("magcald-bridge", sink);
    if (std::getenv("JOURNAL_STREAM"))
        logger->set_pattern("<%l> %v");
    else
        logger->set_pattern("%Y-%m-%d %H:%M:%S.%e %^%l%$ %v");
    logger->set_level(spdlog::level::from_str(level));
    spdlog::set_default_logger(logger);
}

}  // namespace

int main(int argc, char** argv) {
    // Anyone on the system bus may send the bridge a unicast message of up to the bus's message size
    // limit, and sd-bus reads it whole before a match rule can refuse it. With glibc's dynamic mmap
    // threshold such a buffer (22 MB for a forged batch of 250 000 sensors) came from the heap and stayed
    // in RSS after it was freed (+14 MB); above a fixed threshold it is mapped and given back on free.
    mallopt(M_MMAP_THRESHOLD, 256 * 1024);
    CLI::App app{"magcald-bridge — magcald's headings as NMEA 0183 and Signal K for chart plotters, gpsd and Signal K server"};
    std::string config_file = "/etc/magcald/bridge.conf";
    bool check_only = false;
    app.add_option("--config", config_file, "the bridge's configuration file (TOML)")->capture_default_str();
    app.add_flag("--check-config", check_only, "validate the configuration, print every problem, and exit");
    app.set_version_flag("--version", MAGCALD_VERSION);
    CLI11_PARSE(app, argc, argv);

    auto load = magcald::bridge::load_bridge_config(config_file);
    if (check_only) {
        for (const auto& m : load.errors) std::cerr << m.to_string() << '\n';
        if (!load.ok()) {
            std::cerr << "magcald-bridge: " << config_file << " is invalid (" << load.errors.size()
                      << (load.errors.size() == 1 ? " problem)\n" : " problems)\n");
            return 1;
        }
        std::cout << "magcald-bridge: " << config_file << " is valid\n";
        return 0;
    }

    magcald::bridge::block_signals();
    setup_logging(load.ok() ? load.config.log_level : "info");
    if (!load.ok()) {
        for (const auto& m : load.errors) magcald::log::critical("{}", m.to_string());
        magcald::log::critical("{} is invalid; not starting", config_file);
        return 1;
    }
    try {
        magcald::bridge::Bridge bridge(load.config);
        return bridge.run();
    } catch (const std::exception& e) {
        magcald::log::critical("{}", e.what());
        return 1;
    }
}
