// scan_json (lib/common/json_scan): the bounds checked before a JSON DOM is built, and the lines of a
// list's elements. Known answers on small hand-written texts.
#include <gtest/gtest.h>

#include "common/json_scan.hpp"

using namespace magcal;

namespace {
constexpr JsonScanLimits kLimits{4, 20};
}

TEST(JsonScan, WithinTheLimitsGivesTheLinesOfTheListsElements) {
    const std::string doc = "{\"format\": \"x\", \"note\": \"a \\\"calibrations\\\": [\",\n"
                            " \"calibrations\": [\n  {\"a\": [1, 2]},\n\n  {\"b\": {\"c\": null}}]}";
    const JsonScan s = scan_json(doc, kLimits, "calibrations");
    EXPECT_EQ(s.error, "");
    EXPECT_EQ(s.element_lines, (std::vector<int>{3, 5}));
    EXPECT_EQ(scan_json("[\n{}, {},\n{}]", kLimits).element_lines, (std::vector<int>{2, 2, 3}));
    EXPECT_EQ(scan_json("\n\n {\"bias_uT\": [1, 2, 3]}", kLimits).element_lines, (std::vector<int>{3}));   // one object
    EXPECT_EQ(scan_json("[1e-400, -0.5E+3, true, false, null]", kLimits).error, "");   // an underflow is 0
}

TEST(JsonScan, EachLimitStopsAtItsLine) {
    JsonScan s = scan_json("[\n[\n[\n[\n[]]]]]", kLimits);
    EXPECT_EQ(s.error, "nested deeper than 4 levels");
    EXPECT_EQ(s.error_line, 5);
    s = scan_json(std::string(4 << 20, '['), {16, 1 << 18});   // 4 MiB of '[': stops at level 17 at once
    EXPECT_EQ(s.error, "nested deeper than 16 levels");
    s = scan_json("[0,0,0,0,0,0,0,0,0,0,\n0,0,0,0,0,0,0,0,0,0]", kLimits);   // 21 values
    EXPECT_EQ(s.error, "more than 20 JSON values");
    EXPECT_EQ(s.error_line, 2);
    s = scan_json("{\"a\":\n  [1, 1e400]}", kLimits);
    EXPECT_EQ(s.error, "the number 1e400 is beyond the range of a double");
    EXPECT_EQ(s.error_line, 2);
    EXPECT_EQ(scan_json("[-1e309]", kLimits).error, "the number -1e309 is beyond the range of a double");
}

TEST(JsonScan, WhatItCannotJudgeIsLeftToTheParser) {
    // Malformed text ends the scan without an error; the parser then stops at the same place or earlier.
    for (const char* bad : {"]", "[\"open", "[\"a\nb\"]", "[1 @ 2]", "{\"a\" 1}"}) EXPECT_EQ(scan_json(bad, kLimits).error, "") << bad;
    // A string's escaped quote and brackets inside strings do not count.
    EXPECT_EQ(scan_json("[\"[[[[[[\\\"]]]]\"]", kLimits).error, "");
}
