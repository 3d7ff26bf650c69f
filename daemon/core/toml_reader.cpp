#include "toml_reader.hpp"

#include <fstream>
#include <sstream>

namespace magcald {

std::optional<toml::table> parse_toml(const std::string& text, const std::string& name, std::vector<ConfigMessage>& errors) {
    if (text.size() > kMaxFileBytes) {
        errors.push_back({name, 0, "", fmt::format("file too large ({} bytes); expected a TOML file under {} bytes", text.size(), kMaxFileBytes)});
        return std::nullopt;
    }
    if (text.find('\0') != std::string::npos) {
        errors.push_back({name, 0, "", "not a text file (contains NUL bytes); expected TOML"});
        return std::nullopt;
    }
    try {
        return toml::parse(text, name);
    } catch (const toml::parse_error& e) {
        errors.push_back({name, static_cast<int>(e.source().begin.line), "",
                          fmt::format("syntax error: {}", e.description())});
    } catch (const std::exception& e) {   // toml++ may throw others on pathological input
        errors.push_back({name, 0, "", fmt::format("cannot be parsed as TOML: {}", e.what())});
    }
    return std::nullopt;
}

std::optional<std::string> read_text(const std::filesystem::path& p, std::string& why) {
    std::error_code ec;
    auto size = std::filesystem::file_size(p, ec);
    if (ec) { why = ec.message(); return std::nullopt; }
    if (size > kMaxFileBytes) { why = fmt::format("file too large ({} bytes); expected a TOML file under {} bytes", size, kMaxFileBytes); return std::nullopt; }
    std::ifstream in(p, std::ios::binary);
    if (!in) { why = "cannot be opened for reading"; return std::nullopt; }
    std::ostringstream ss;
    ss << in.rdbuf();
    if (in.bad()) { why = "read error"; return std::nullopt; }
    return ss.str();
}

}  // namespace magcald
