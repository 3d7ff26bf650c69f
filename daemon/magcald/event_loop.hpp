#pragma once
// The daemon's single event loop (design.md "main"): poll() over the sd-bus fd, the Service's eventfd,
// a timerfd for low-rate PropertiesChanged / watchdog / sweep timeouts, and a signalfd (TERM, INT, HUP).
// Every D-Bus emission happens on this thread (toolchain.md §2.6).
#include <filesystem>

#include "config.hpp"

namespace magcald {

struct LoopOptions {
    std::filesystem::path config_dir;   // re-read on SIGHUP
    double property_rate_hz = 2.0;      // PropertiesChanged of live values at most this often
};

// Blocks TERM/INT/HUP for the whole process; must run before any thread is started.
void block_loop_signals();

// Runs the daemon until SIGTERM/SIGINT. Returns the process exit code (0 after a clean shutdown).
int run_daemon(Config config, const LoopOptions& options);

}  // namespace magcald
