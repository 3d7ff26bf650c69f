#pragma once
// Strict TOML reading shared by magcald's config files (daemon/core/config.cpp) and the bridge's (daemon/bridge):
// every key read is remembered, unknown keys, wrong types and out-of-range values become ConfigMessages
// naming file, line and dotted key ("bridge.conf:4: nmea.rate_hz: expected a number from 1 to 50 (got 80)").
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include <fmt/format.h>
#include <toml++/toml.h>

#include "config_message.hpp"

namespace magcald {

inline constexpr std::size_t kMaxFileBytes = kConfigFileMaxBytes;

inline std::string type_name(const toml::node& n) {
    switch (n.type()) {
        case toml::node_type::string: return "a string";
        case toml::node_type::integer: return "an integer";
        case toml::node_type::floating_point: return "a number";
        case toml::node_type::boolean: return "a boolean";
        case toml::node_type::array: return "an array";
        case toml::node_type::table: return "a table";
        case toml::node_type::date: return "a date";
        case toml::node_type::time: return "a time";
        case toml::node_type::date_time: return "a date-time";
        default: return "nothing";
    }
}

inline std::string fmt_number(double v) { return fmt::format("{}", v); }

// Reads keys of one table, remembering which were used, reporting problems into `errors`.
class TableReader {
public:
    TableReader(const toml::table& table, std::string file, std::string prefix, int table_line,
                std::vector<ConfigMessage>& errors)
        : t_(table), file_(std::move(file)), prefix_(std::move(prefix)), table_line_(table_line), errors_(errors) {}

    std::string key_path(std::string_view key) const { return prefix_.empty() ? std::string(key) : prefix_ + "." + std::string(key); }
    int line_of(std::string_view key) const {
        const toml::node* n = t_.get(key);
        return n ? static_cast<int>(n->source().begin.line) : table_line_;
    }
    void error(std::string_view key, std::string text, int line = -1) {
        errors_.push_back({file_, line >= 0 ? line : line_of(key), key.empty() ? prefix_ : key_path(key), std::move(text)});
    }
    const toml::node* get(std::string_view key) {
        used_.insert(std::string(key));
        return t_.get(key);
    }
    bool has(std::string_view key) const { return t_.contains(key); }

    std::optional<double> number(std::string_view key, double lo, double hi, std::string_view what = {}) {
        const toml::node* n = get(key);
        if (!n) return std::nullopt;
        if (!n->is_number()) {
            error(key, fmt::format("expected {} (got {})", what.empty() ? range_text(lo, hi) : what, type_name(*n)));
            return std::nullopt;
        }
        double v = n->value<double>().value_or(NAN);
        if (!std::isfinite(v) || v < lo || v > hi) {
            error(key, fmt::format("expected {} (got {})", what.empty() ? range_text(lo, hi) : what, fmt_number(v)));
            return std::nullopt;
        }
        return v;
    }
    std::optional<std::int64_t> integer(std::string_view key, std::int64_t lo, std::int64_t hi, bool hex = false) {
        const toml::node* n = get(key);
        if (!n) return std::nullopt;
        std::string range = hex ? fmt::format("an integer from {:#04x} to {:#04x}", lo, hi)
                                : fmt::format("an integer from {} to {}", lo, hi);
        if (!n->is_integer()) {
            error(key, fmt::format("expected {} (got {})", range, type_name(*n)));
            return std::nullopt;
        }
        std::int64_t v = *n->value<std::int64_t>();
        if (v < lo || v > hi) {
            error(key, hex ? fmt::format("expected {} (got {:#04x})", range, v) : fmt::format("expected {} (got {})", range, v));
            return std::nullopt;
        }
        return v;
    }
    std::optional<bool> boolean(std::string_view key) {
        const toml::node* n = get(key);
        if (!n) return std::nullopt;
        if (!n->is_boolean()) {
            error(key, fmt::format("expected true or false (got {})", type_name(*n)));
            return std::nullopt;
        }
        return *n->value<bool>();
    }
    std::optional<std::string> string(std::string_view key, std::string_view expected = "a string") {
        const toml::node* n = get(key);
        if (!n) return std::nullopt;
        if (!n->is_string()) {
            error(key, fmt::format("expected {} (got {})", expected, type_name(*n)));
            return std::nullopt;
        }
        return *n->value<std::string>();
    }
    std::optional<std::string> one_of(std::string_view key, const std::vector<std::string>& choices) {
        std::string list = join(choices);
        auto s = string(key, "one of " + list);
        if (!s) return std::nullopt;
        if (std::find(choices.begin(), choices.end(), *s) == choices.end()) {
            error(key, fmt::format("expected one of {} (got \"{}\")", list, *s));
            return std::nullopt;
        }
        return s;
    }
    const toml::table* subtable(std::string_view key) {
        const toml::node* n = get(key);
        if (!n) return nullptr;
        if (!n->is_table()) {
            error(key, fmt::format("expected a table (got {})", type_name(*n)));
            return nullptr;
        }
        return n->as_table();
    }
    void require(std::string_view key, std::string_view expected) {
        if (!has(key)) error(key, fmt::format("missing; expected {}", expected), table_line_);
    }
    // Every key not read is unknown.
    void reject_unknown(const std::vector<std::string>& known) {
        for (auto&& [k, node] : t_) {
            std::string key(k.str());
            if (used_.count(key)) continue;
            errors_.push_back({file_, static_cast<int>(node.source().begin.line), key_path(key),
                               fmt::format("unknown key; expected one of {}", join(known))});
        }
    }
    const std::string& file() const { return file_; }

    static std::string join(const std::vector<std::string>& v) {
        std::string out;
        for (std::size_t i = 0; i < v.size(); ++i) out += (i ? ", " : "") + v[i];
        return out;
    }

private:
    static std::string range_text(double lo, double hi) {
        return fmt::format("a number from {} to {}", fmt_number(lo), fmt_number(hi));
    }
    const toml::table& t_;
    std::string file_, prefix_;
    int table_line_;
    std::vector<ConfigMessage>& errors_;
    std::set<std::string> used_;
};

// Parses text with toml++; a syntax error, an oversized or a binary file becomes one message.
std::optional<toml::table> parse_toml(const std::string& text, const std::string& name, std::vector<ConfigMessage>& errors);

// Reads a config file whole (at most kMaxFileBytes); on failure returns nullopt and says why.
std::optional<std::string> read_text(const std::filesystem::path& p, std::string& why);

}  // namespace magcald
