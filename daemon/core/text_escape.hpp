#pragma once
// Text from outside (a client's `source`, a sensor name from a call, file content quoted in a message)
// made safe for one log line and for stored provenance: control characters (C0, DEL, C1), the
// bidirectional controls (U+061C, U+200E/F, U+202A–U+202E, U+2066–U+2069) and bytes that are not UTF-8
// are written as escapes, so no input can start a forged log line or reorder what a person reads.
// Printable text, µ and σ̂ included, passes unchanged; a backslash is doubled so escapes are unambiguous.
#include <string>
#include <string_view>

namespace magcald {

// "\n" -> "\\n", "\t" -> "\\t", other controls and invalid bytes -> "\\xNN", bidi -> "\\u{202E}".
// keep_backslash: for whole log lines, whose own text may quote an escaped value already.
std::string escape_untrusted(std::string_view text, bool keep_backslash = false);
// True when escape_untrusted(text) == text.
bool is_clean_text(std::string_view text);

}  // namespace magcald
