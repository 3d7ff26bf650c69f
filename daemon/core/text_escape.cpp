// Escaping of untrusted text for logs and stored provenance (see text_escape.hpp).
#include "text_escape.hpp"

#include <fmt/format.h>

namespace magcald {
namespace {

bool is_bidi_control(char32_t c) {
    return c == 0x061C || c == 0x200E || c == 0x200F || (c >= 0x202A && c <= 0x202E) || (c >= 0x2066 && c <= 0x2069);
}

// Decodes one UTF-8 sequence at text[i]; returns its length, 0 when it is not valid UTF-8
// (overlong forms, surrogates and code points beyond U+10FFFF are invalid).
std::size_t decode(std::string_view text, std::size_t i, char32_t& out) {
    const auto b = [&](std::size_t k) { return static_cast<unsigned char>(text[i + k]); };
    const unsigned char c = b(0);
    std::size_t len = 0;
    char32_t cp = 0;
    if (c < 0x80) return out = c, 1;
    if ((c & 0xE0) == 0xC0) len = 2, cp = c & 0x1F;
    else if ((c & 0xF0) == 0xE0) len = 3, cp = c & 0x0F;
    else if ((c & 0xF8) == 0xF0) len = 4, cp = c & 0x07;
    else return 0;
    if (i + len > text.size()) return 0;
    for (std::size_t k = 1; k < len; ++k) {
        if ((b(k) & 0xC0) != 0x80) return 0;
        cp = (cp << 6) | (b(k) & 0x3F);
    }
    static constexpr char32_t kMin[] = {0, 0, 0x80, 0x800, 0x10000};
    if (cp < kMin[len] || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) return 0;
    out = cp;
    return len;
}

}  // namespace

std::string escape_untrusted(std::string_view text, bool keep_backslash) {
    std::string out;
    out.reserve(text.size());
    for (std::size_t i = 0; i < text.size();) {
        char32_t cp = 0;
        const std::size_t len = decode(text, i, cp);
        if (len == 0) {
            out += fmt::format("\\x{:02x}", static_cast<unsigned char>(text[i]));
            ++i;
            continue;
        }
        if (cp == '\\') out += keep_backslash ? "\\" : "\\\\";
        else if (cp == '\n') out += "\\n";
        else if (cp == '\r') out += "\\r";
        else if (cp == '\t') out += "\\t";
        else if (cp < 0x20 || cp == 0x7F) out += fmt::format("\\x{:02x}", static_cast<unsigned>(cp));
        else if ((cp >= 0x80 && cp < 0xA0) || is_bidi_control(cp)) out += fmt::format("\\u{{{:04X}}}", static_cast<unsigned>(cp));
        else out.append(text.substr(i, len));
        i += len;
    }
    return out;
}

bool is_clean_text(std::string_view text) { return escape_untrusted(text) == text; }

}  // namespace magcald
