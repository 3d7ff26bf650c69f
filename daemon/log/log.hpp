#pragma once
// The daemons' logging calls: magcald::log::info("sensor {}: {}", name, why) and so on, the same text
// and levels as spdlog's spdlog::info(...), through spdlog's default logger.
//
// Why not spdlog::info directly: its first call in a translation unit instantiates the logger's whole
// formatting path (about 3 s of g++ at -O2 -g per file, 18 files). Here each call formats with
// fmt::vformat (compiled once in libfmt) and hands the string to write(), compiled once in log.cpp.
// A call without arguments is plain text, never formatted (as spdlog's: "{}" stays "{}").
#include <fmt/core.h>

#include <string>
#include <string_view>
#include <utility>

namespace magcald::log {

enum class Level { debug, info, warn, error, critical };

// Whether the default logger writes this level now (the message is only formatted if so).
bool enabled(Level level) noexcept;
// Writes one finished message at this level.
void write(Level level, std::string_view message);

template <typename... Args>
void at(Level level, fmt::format_string<Args...> format, Args&&... args) {
    if (enabled(level)) write(level, fmt::vformat(format, fmt::make_format_args(args...)));
}

// clang-format off
inline void debug(std::string_view text)    { if (enabled(Level::debug)) write(Level::debug, text); }
inline void info(std::string_view text)     { if (enabled(Level::info)) write(Level::info, text); }
inline void warn(std::string_view text)     { if (enabled(Level::warn)) write(Level::warn, text); }
inline void error(std::string_view text)    { if (enabled(Level::error)) write(Level::error, text); }
inline void critical(std::string_view text) { if (enabled(Level::critical)) write(Level::critical, text); }

template <typename A, typename... Args> void debug(fmt::format_string<A, Args...> f, A&& a, Args&&... args)    { at<A, Args...>(Level::debug, f, std::forward<A>(a), std::forward<Args>(args)...); }
template <typename A, typename... Args> void info(fmt::format_string<A, Args...> f, A&& a, Args&&... args)     { at<A, Args...>(Level::info, f, std::forward<A>(a), std::forward<Args>(args)...); }
template <typename A, typename... Args> void warn(fmt::format_string<A, Args...> f, A&& a, Args&&... args)     { at<A, Args...>(Level::warn, f, std::forward<A>(a), std::forward<Args>(args)...); }
template <typename A, typename... Args> void error(fmt::format_string<A, Args...> f, A&& a, Args&&... args)    { at<A, Args...>(Level::error, f, std::forward<A>(a), std::forward<Args>(args)...); }
template <typename A, typename... Args> void critical(fmt::format_string<A, Args...> f, A&& a, Args&&... args) { at<A, Args...>(Level::critical, f, std::forward<A>(a), std::forward<Args>(args)...); }
// clang-format on

}  // namespace magcald::log
