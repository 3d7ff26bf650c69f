#pragma once
// Reads magnetometer samples from CSV text (magcalctl fit/report, recorded sweeps).
//
// Accepted input: an optional header line, '#' comment lines (and trailing "# ..." comments),
// blank lines, fields separated by ',' or ';' or runs of spaces and tabs (detected from the first line).
// Columns: named x,y,z or mx,my,mz (any case); else the first three numeric columns; a
// ColumnSpec overrides both. A column named t, time, t_s, time_s or timestamp is kept as time.
// Every error says "SOURCE:LINE: what" so a person can open the file at the right place.
// The parser works on a string_view and allocates only the output vectors (it is a fuzz target).
#include <array>
#include <iosfwd>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "common/result.hpp"
#include "common/types.hpp"

namespace magcal {

// The largest CSV accepted (bytes) and its longest line: a sample row is under 100 bytes, so 4 KiB is
// far beyond any real row, and 64 MiB holds over half a million rows, more than any sweep keeps.
// Readers of files and streams (FIFOs, devices) stop at these bounds too (RELIABILITY.md, "Limits").
inline constexpr std::size_t kCsvMaxBytes = std::size_t{64} << 20;
inline constexpr std::size_t kCsvMaxLineBytes = 4096;

// Three column selectors, each a 1-based column number ("2") or a header name ("mag_x").
using ColumnSpec = std::array<std::string, 3>;

// Parses "I,J,K" as given to --columns; error code "bad_columns".
Result<ColumnSpec> parse_column_spec(std::string_view text);

struct CsvOptions {
    std::string source = "<input>";      // file name used in error messages
    std::optional<ColumnSpec> columns;   // override of the x,y,z column choice
};

struct CsvSamples {
    std::vector<Vec3> xyz;               // in the file's units (the caller converts)
    std::vector<double> t;               // empty unless a time column exists
    std::vector<int> line;               // 1-based source line of each sample
    std::array<std::string, 3> column_names;  // header names used, or "column N"
    bool has_header = false;
};

// Error code "bad_csv"; message "SOURCE:LINE: what".
Result<CsvSamples> read_csv_samples(std::string_view text, const CsvOptions& options = {});
Result<CsvSamples> read_csv_samples(std::istream& in, const CsvOptions& options = {});

// A generic pick of named numeric columns, for side files such as reference headings.
struct CsvColumnRequest {
    std::vector<std::string> names;      // accepted header names (case-insensitive)
    bool required = true;
};
struct CsvColumns {
    std::vector<std::vector<double>> values;  // one vector per request (empty when absent)
    std::vector<bool> present;
    std::size_t rows = 0;
};
// Needs a header; error code "bad_csv" with "SOURCE:LINE: what".
Result<CsvColumns> read_csv_columns(std::string_view text, std::span<const CsvColumnRequest> requests,
                                    std::string_view source = "<input>");

}  // namespace magcal
