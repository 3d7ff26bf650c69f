#pragma once
// NMEA 0183 heading sentences (HDG, HDT, HDM) as the standard lays them out: "$" talker+type, fields,
// "*" and a two-digit hex checksum (XOR of every character between "$" and "*"), CR LF. Headings carry
// one decimal and are rounded into [0.0, 359.9] (359.95 becomes 0.0, never 360.0). A NaN heading makes
// no sentence. Pure formatting: no allocation, the sentence lives in a fixed buffer.
#include <array>
#include <cstddef>
#include <cstdint>
#include <string_view>

namespace magcal::nav {

// NMEA 0183 limits a sentence to 82 characters including "$" and CR LF.
inline constexpr std::size_t kMaxSentence = 82;

struct Sentence {
    std::array<char, kMaxSentence + 1> text{};
    std::size_t size = 0;   // 0: no sentence (the heading was unknown)
    bool empty() const { return size == 0; }
    std::string_view view() const { return {text.data(), size}; }
};

// XOR of the characters of `body` (the part between "$" and "*").
std::uint8_t checksum(std::string_view body);

// A talker ID: two characters, upper-case letters or digits (e.g. "HC" magnetic compass, "HE" gyro).
bool valid_talker(std::string_view talker);

// Heading in tenths of a degree, 0..3599, rounded half up after wrapping into [0, 360); -1 when not finite.
int heading_tenths(double deg);

// $--HDG,<magnetic heading>,,,<|variation|>,<E|W>*hh: deviation empty (the heading is already
// corrected), variation = declination (east positive; 0.0 is E); a declination that is NaN or beyond
// ±180° leaves both fields empty.
Sentence hdg(std::string_view talker, double magnetic_deg, double declination_deg);
// $--HDT,<true heading>,T*hh
Sentence hdt(std::string_view talker, double true_deg);
// $--HDM,<magnetic heading>,M*hh (deprecated by NMEA, still read by older instruments)
Sentence hdm(std::string_view talker, double magnetic_deg);

}  // namespace magcal::nav
