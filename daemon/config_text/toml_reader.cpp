#include "toml_reader.hpp"

#include <fstream>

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

namespace {

const char* kind_of(std::filesystem::file_type t) {
    switch (t) {
        case std::filesystem::file_type::directory: return "a directory";
        case std::filesystem::file_type::fifo: return "a FIFO (named pipe)";
        case std::filesystem::file_type::socket: return "a socket";
        case std::filesystem::file_type::block: return "a block device";
        case std::filesystem::file_type::character: return "a character device";
        default: return "not a regular file";
    }
}

}  // namespace

std::optional<std::string> read_text(const std::filesystem::path& p, std::string& why) {
    std::error_code ec;
    const auto st = std::filesystem::status(p, ec);   // follows links: a sensors.d entry may link to a file
    if (ec) { why = ec.message(); return std::nullopt; }
    if (st.type() != std::filesystem::file_type::regular) {
        why = fmt::format("is {}; expected a regular TOML file", kind_of(st.type()));
        return std::nullopt;
    }
    std::ifstream in(p, std::ios::binary);
    if (!in) { why = "cannot be opened for reading"; return std::nullopt; }
    // At most one byte more than allowed, even when the file grows after the check above.
    std::string text(kMaxFileBytes + 1, '\0');
    in.read(text.data(), static_cast<std::streamsize>(text.size()));
    if (in.bad()) { why = "read error"; return std::nullopt; }
    text.resize(static_cast<std::size_t>(in.gcount()));
    if (text.size() > kMaxFileBytes) { why = fmt::format("file too large (more than {} bytes); expected a TOML file under {} bytes", kMaxFileBytes, kMaxFileBytes); return std::nullopt; }
    return text;
}

}  // namespace magcald
