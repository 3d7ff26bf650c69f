#pragma once
// A JSON text's shape before a JSON library builds it: one pass in constant memory that measures the
// nesting depth, counts the values and checks every number's range, stopping at the first limit with
// its line. A DOM costs ~16 bytes and more per value and nlohmann keeps one stack entry per level, so
// 4 MiB of "[[[[…" costs hundreds of MB once parsed; scanned first it costs nothing. What the scan
// cannot judge (a missing comma, a bad escape, an unknown word) it leaves to the parser, which stops at
// that point: everything a parser builds before its own error has been scanned. No JSON library here.
#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace magcal {

struct JsonScanLimits {
    std::size_t depth;   // levels of [ and { (the top-level container is level 1)
    std::size_t values;  // numbers, strings (keys too), literals, arrays and objects
};

struct JsonScan {
    std::string error;   // "" when within the limits; else e.g. "nested deeper than 16 levels"
    int error_line = 0;  // 1-based line of the value at fault
    // The line where each element object of the list starts: the top-level array's, or the array under
    // the top-level object's key `list_key`; failing both, the top-level object itself.
    std::vector<int> element_lines;
};

JsonScan scan_json(std::string_view text, const JsonScanLimits& limits, std::string_view list_key = {});

}  // namespace magcal
