#include "common/json_scan.hpp"

#include <cctype>
#include <cmath>
#include <cstdlib>

namespace magcal {

JsonScan scan_json(std::string_view text, const JsonScanLimits& limits, std::string_view list_key) {
    JsonScan scan;
    auto stop = [&](int line, std::string what) {
        scan.error = std::move(what);
        scan.error_line = line;
        return scan;
    };
    std::size_t depth = 0, values = 0, list_depth = 0;  // list_depth: the list array's level (0: none open)
    char top = 0;                                       // the top-level value's '{' or '['
    int line = 1, top_object_line = 0;
    std::string_view top_key, last_string;
    for (std::size_t i = 0; i < text.size(); ++i) {
        const char c = text[i];
        if (c == '\n') {
            ++line;
            continue;
        }
        if (c == ' ' || c == '\t' || c == '\r' || c == ',') continue;
        if (c == ':') {
            if (depth == 1 && top == '{') top_key = last_string;
            continue;
        }
        if (c == ']' || c == '}') {
            if (depth == 0) return scan;  // the parser says what is wrong
            if (depth == list_depth) list_depth = 0;
            --depth;
            continue;
        }
        if (++values > limits.values) return stop(line, "more than " + std::to_string(limits.values) + " JSON values");
        if (c == '[' || c == '{') {
            if (list_depth > 0 && depth == list_depth && c == '{') scan.element_lines.push_back(line);
            if (depth == 0 && c == '{') top_object_line = line;
            if (depth == limits.depth) return stop(line, "nested deeper than " + std::to_string(limits.depth) + " levels");
            if (++depth == 1) top = c;
            if (c == '[' && list_depth == 0 && (depth == 1 || (depth == 2 && !list_key.empty() && top_key == list_key)))
                list_depth = depth;
            continue;
        }
        if (c == '"') {
            const std::size_t start = i + 1;
            for (++i; i < text.size() && text[i] != '"'; ++i) {
                if (text[i] == '\\') ++i;
                else if (text[i] == '\n') return scan;  // not JSON: the parser's message
            }
            if (i >= text.size()) return scan;
            last_string = text.substr(start, i - start);
            continue;
        }
        std::size_t end = i;
        while (end < text.size() && std::string_view("-+.eE0123456789").find(text[end]) != std::string_view::npos) ++end;
        if (end > i) {
            // strtod, as nlohmann converts: an overflow is ±inf (no measurement is), an underflow 0 (harmless).
            const std::string token(text.substr(i, end - i));
            char* stop_at = nullptr;
            const double v = std::strtod(token.c_str(), &stop_at);
            if (stop_at == token.c_str() + token.size() && std::isinf(v))
                return stop(line, "the number " + token.substr(0, 40) + " is beyond the range of a double");
            i = end - 1;
            continue;
        }
        while (end < text.size() && std::isalpha(static_cast<unsigned char>(text[end]))) ++end;  // true, false, null
        if (end == i) return scan;  // a character JSON does not have: the parser's message
        i = end - 1;
    }
    if (scan.element_lines.empty() && top_object_line > 0) scan.element_lines.push_back(top_object_line);
    return scan;
}

}  // namespace magcal
