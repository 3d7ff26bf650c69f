// escape_untrusted (daemon/core/text_escape.hpp): known answers for every class it escapes, and text it
// must leave alone (the daemon's own messages with µ, σ̂, ‖b‖).
#include <gtest/gtest.h>

#include "core/text_escape.hpp"

using magcald::escape_untrusted;

TEST(TextEscape, ControlBidiAndInvalidBytesBecomeVisibleEscapes) {
    EXPECT_EQ(escape_untrusted("a\nb\r\tc"), "a\\nb\\r\\tc");
    EXPECT_EQ(escape_untrusted(std::string("x\0y\x1b[2J\x7f", 8)), "x\\x00y\\x1b[2J\\x7f");
    EXPECT_EQ(escape_untrusted("\xE2\x80\xAE" "abc\xE2\x81\xA6"), "\\u{202E}abc\\u{2066}");   // RLO, LRI
    EXPECT_EQ(escape_untrusted("\xC2\x85"), "\\u{0085}");                                      // C1 NEL
    EXPECT_EQ(escape_untrusted("\xff\xC0\xAF" "ok"), "\\xff\\xc0\\xafok");                     // invalid, overlong '/'
    EXPECT_EQ(escape_untrusted("\xED\xA0\x80"), "\\xed\\xa0\\x80");                            // a surrogate
    EXPECT_EQ(escape_untrusted("\xE2\x80"), "\\xe2\\x80");                                     // cut short
    EXPECT_EQ(escape_untrusted("a\\nb"), "a\\\\nb");             // a backslash is doubled: escapes stay unambiguous
    EXPECT_EQ(escape_untrusted("a\\nb", true), "a\\nb");          // ... except in whole log lines
}

TEST(TextEscape, PrintableTextPassesUnchanged) {
    const std::string own = "calibration of s00 accepted (good, σ̂ = 0.390 µT, ‖b‖ = 51.2 µT) — cal_2026.json";
    EXPECT_EQ(escape_untrusted(own), own);
    EXPECT_TRUE(magcald::is_clean_text(own));
    EXPECT_FALSE(magcald::is_clean_text("two\nlines"));
}
