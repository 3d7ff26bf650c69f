// magcald: calibrates magnetometers and serves calibrated vectors and headings on D-Bus.
//   magcald [--config DIR] [--check-config]
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <memory>

#include <CLI/CLI.hpp>
#include <spdlog/pattern_formatter.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include "log/log.hpp"

#include "config.hpp"
#include "event_loop.hpp"
#include "text_escape.hpp"

namespace {

// Every message is one line whatever it quotes: control and bidi characters in the text (a client's
// string, a file's content) are escaped before the pattern is applied, so no input can forge a line.
class EscapingFormatter final : public spdlog::formatter {
public:
    explicit EscapingFormatter(std::string pattern) : pattern_(std::move(pattern)), inner_(pattern_) {}
    void format(const spdlog::details::log_msg& msg, spdlog::memory_buf_t& dest) override {
        const std::string_view text(msg.payload.data(), msg.payload.size());
        const std::string escaped = magcald::escape_untrusted(text, true);
        if (escaped == text) {
            inner_.format(msg, dest);
            return;
        }
        spdlog::details::log_msg copy = msg;
        copy.payload = spdlog::string_view_t(escaped.data(), escaped.size());
        inner_.format(copy, dest);
        msg.color_range_start = copy.color_range_start;   // where the sink colours the level
        msg.color_range_end = copy.color_range_end;
    }
    std::unique_ptr<spdlog::formatter> clone() const override { return std::make_unique<EscapingFormatter>(pattern_); }

private:
    std::string pattern_;
    spdlog::pattern_formatter inner_;
};

// Logs go to stderr; under systemd (JOURNAL_STREAM set) journald adds its own timestamps.
void setup_logging() {
    auto sink = std::make_shared<spdlog::sinks::stderr_color_sink_mt>();
    auto logger = std::make_shared<spdlog::logger>("magcald", sink);
    logger->set_formatter(std::make_unique<EscapingFormatter>(std::getenv("JOURNAL_STREAM") ? "<%l> %v"
                                                                                            : "%Y-%m-%d %H:%M:%S.%e %^%l%$ %v"));
    spdlog::set_default_logger(logger);
}

// A configuration that cannot be loaded: the unit's RestartPreventExitStatus= names it, so a broken
// configuration stops the unit with its messages in the journal instead of a restart loop (EX_CONFIG).
constexpr int kExitConfig = 78;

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
        for (const auto& m : load.errors) magcald::log::critical("{}", m.to_string());
        magcald::log::critical("magcald: configuration in {} is invalid; not starting (exit status {}: the unit does not restart)",
                         config_dir, kExitConfig);
        return kExitConfig;
    }
    if (load.global_missing)
        magcald::log::warn("no {}/magcald.conf: running on the built-in defaults (config/README.md lists them)", config_dir);
    magcald::LoopOptions options;
    options.config_dir = config_dir;
    return magcald::run_daemon(std::move(load.config), options);
}
