#include "config_message.hpp"

#include <fmt/format.h>

namespace magcald {

std::string ConfigMessage::to_string() const {
    std::string out = file;
    if (line > 0) out += fmt::format(":{}", line);
    out += ": ";
    if (!key.empty()) out += key + ": ";
    return out + text;
}

}  // namespace magcald
