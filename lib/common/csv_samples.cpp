#include "common/csv_samples.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <istream>
#include <iterator>

namespace magcal {
namespace {

constexpr std::array<std::string_view, 5> kTimeNames{"t", "time", "t_s", "time_s", "timestamp"};

bool iequals(std::string_view a, std::string_view b) {
    return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
               auto lower = [](char c) { return (c >= 'A' && c <= 'Z') ? char(c - 'A' + 'a') : c; };
               return lower(x) == lower(y);
           });
}

std::string_view trim(std::string_view s) {
    while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
    while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
    if (s.size() >= 2 && s.front() == '"' && s.back() == '"') s = s.substr(1, s.size() - 2);
    return s;
}

// A field quoted in an error message: short and printable, whatever the file holds.
std::string printable(std::string_view s) {
    std::string out;
    for (char c : s.substr(0, 24)) out += (c >= 0x20 && c < 0x7f) ? c : '?';
    if (s.size() > 24) out += "...";
    return out;
}

bool parse_number(std::string_view f, double& v) {
    if (!f.empty() && f.front() == '+') f.remove_prefix(1);
    if (f.empty()) return false;
    auto [end, ec] = std::from_chars(f.data(), f.data() + f.size(), v);
    return ec == std::errc() && end == f.data() + f.size();
}

// Walks the text line by line; strips comments and blank lines, keeps the line number.
class Lines {
public:
    explicit Lines(std::string_view text) : text_(text) {
        if (text_.substr(0, 3) == "\xEF\xBB\xBF") text_.remove_prefix(3);  // UTF-8 byte order mark
    }
    // Next line with content; false at the end.
    bool next(std::string_view& line) {
        while (pos_ < text_.size()) {
            std::size_t end = text_.find('\n', pos_);
            if (end == std::string_view::npos) end = text_.size();
            std::string_view raw = text_.substr(pos_, end - pos_);
            pos_ = end + 1;
            ++line_no_;
            if (std::size_t hash = raw.find('#'); hash != std::string_view::npos) raw = raw.substr(0, hash);
            raw = trim(raw);
            if (!raw.empty()) {
                line = raw;
                return true;
            }
        }
        return false;
    }
    int line_no() const { return line_no_; }
    std::size_t newline_count() const { return std::size_t(std::count(text_.begin(), text_.end(), '\n')) + 1; }

private:
    std::string_view text_;
    std::size_t pos_ = 0;
    int line_no_ = 0;
};

char detect_separator(std::string_view line) {
    for (char c : {',', ';'})  // otherwise runs of spaces and tabs
        if (line.find(c) != std::string_view::npos) return c;
    return ' ';
}

// Splits one line into fields without allocating; ' ' means "runs of blanks".
class Fields {
public:
    Fields(std::string_view line, char sep) : line_(line), sep_(sep) {}
    bool next(std::string_view& field) {
        if (done_) return false;
        if (sep_ == ' ') {
            while (pos_ < line_.size() && (line_[pos_] == ' ' || line_[pos_] == '\t')) ++pos_;
            if (pos_ >= line_.size()) return done_ = true, false;
            std::size_t end = pos_;
            while (end < line_.size() && line_[end] != ' ' && line_[end] != '\t') ++end;
            field = trim(line_.substr(pos_, end - pos_));
            pos_ = end;
            return true;
        }
        std::size_t end = line_.find(sep_, pos_);
        if (end == std::string_view::npos) {
            end = line_.size();
            done_ = true;
        }
        field = trim(line_.substr(pos_, end - pos_));
        pos_ = end + 1;
        return true;
    }

private:
    std::string_view line_;
    char sep_;
    std::size_t pos_ = 0;
    bool done_ = false;
};

std::vector<std::string_view> split(std::string_view line, char sep) {
    std::vector<std::string_view> out;
    Fields f(line, sep);
    for (std::string_view s; f.next(s);) out.push_back(s);
    return out;
}

Error csv_error(std::string_view source, int line, const std::string& what) {
    return Error{"bad_csv", std::string(source) + ":" + std::to_string(line) + ": " + what};
}

int find_column(const std::vector<std::string_view>& header, std::string_view name) {
    for (std::size_t i = 0; i < header.size(); ++i)
        if (iequals(header[i], name)) return int(i);
    return -1;
}

// What to extract from each data row: column indices (0-based) and their labels for messages.
struct Plan {
    std::vector<int> columns;
    std::vector<std::string> labels;
};

// Parses every data row (the first is `first`, already read); sink(row, line) takes each row's values
// in plan order, so the caller stores them where they belong without an intermediate table.
template <typename Sink>
Status parse_rows(Lines& lines, std::string_view first, bool first_is_pending, char sep, const Plan& plan,
                  std::string_view source, Sink&& sink) {
    const std::size_t n = plan.columns.size();
    const int last_needed = *std::max_element(plan.columns.begin(), plan.columns.end());
    // Column index -> slot in the plan (or -1), so one pass over the fields suffices.
    std::vector<int> slot(std::size_t(last_needed) + 1, -1);
    for (std::size_t k = 0; k < n; ++k) slot[std::size_t(plan.columns[k])] = int(k);
    std::array<double, 8> row{};
    std::string_view line = first;
    bool have = first_is_pending || lines.next(line);
    while (have) {
        Fields fields(line, sep);
        int index = 0;
        std::size_t filled = 0;
        for (std::string_view f; index <= last_needed && fields.next(f); ++index) {
            const int s = slot[std::size_t(index)];
            if (s < 0) continue;
            double v = 0.0;
            if (!parse_number(f, v))
                return csv_error(source, lines.line_no(),
                                 "column '" + plan.labels[std::size_t(s)] + "' is not a number: '" + printable(f) + "'");
            if (!std::isfinite(v))
                return csv_error(source, lines.line_no(),
                                 "column '" + plan.labels[std::size_t(s)] + "' is not finite: '" + printable(f) + "'");
            row[std::size_t(s)] = v;
            ++filled;
        }
        if (filled < n)
            return csv_error(source, lines.line_no(),
                             "only " + std::to_string(index) + " fields, column " + std::to_string(last_needed + 1) +
                                 " ('" + plan.labels[std::size_t(slot[std::size_t(last_needed)])] + "') is needed");
        sink(row, lines.line_no());
        have = lines.next(line);
    }
    return {};
}

bool is_all_numeric(const std::vector<std::string_view>& fields) {
    double v = 0.0;
    return std::all_of(fields.begin(), fields.end(), [&](std::string_view f) { return parse_number(f, v); });
}

int find_time_column(const std::vector<std::string_view>& header) {
    for (std::string_view name : kTimeNames)
        if (int c = find_column(header, name); c >= 0) return c;
    return -1;
}

// Chooses the x,y,z columns (an explicit override, then x,y,z / mx,my,mz names, then first numeric ones).
Result<std::array<int, 3>> choose_xyz(const std::vector<std::string_view>& header, bool has_header,
                                      const std::vector<std::string_view>& first_data, int time_col,
                                      const CsvOptions& options, int header_line) {
    std::array<int, 3> cols{-1, -1, -1};
    if (options.columns) {
        for (std::size_t k = 0; k < 3; ++k) {
            const std::string& sel = (*options.columns)[k];
            double num = 0.0;
            if (parse_number(sel, num)) {
                if (num < 1 || num != std::floor(num) || num > 10000)
                    return csv_error(options.source, header_line, "column number '" + sel + "' must be 1 or more");
                cols[k] = int(num) - 1;
            } else {
                cols[k] = has_header ? find_column(header, sel) : -1;
                if (cols[k] < 0)
                    return csv_error(options.source, header_line,
                                     has_header ? "no column named '" + printable(sel) + "' in the header"
                                                : "column '" + printable(sel) + "' named but the file has no header");
            }
        }
        if (cols[0] == cols[1] || cols[0] == cols[2] || cols[1] == cols[2])
            return csv_error(options.source, header_line, "the three --columns must be different columns");
        return cols;
    }
    if (has_header) {
        for (auto names : {std::array<std::string_view, 3>{"x", "y", "z"}, std::array<std::string_view, 3>{"mx", "my", "mz"}}) {
            std::array<int, 3> c{find_column(header, names[0]), find_column(header, names[1]), find_column(header, names[2])};
            if (c[0] >= 0 && c[1] >= 0 && c[2] >= 0) return c;
        }
    }
    std::size_t found = 0;
    double v = 0.0;
    for (std::size_t i = 0; i < first_data.size() && found < 3; ++i)
        if (int(i) != time_col && parse_number(first_data[i], v)) cols[found++] = int(i);
    if (found < 3)
        return csv_error(options.source, header_line,
                         "need three numeric columns (x,y,z), found " + std::to_string(found));
    return cols;
}

}  // namespace

Result<ColumnSpec> parse_column_spec(std::string_view text) {
    ColumnSpec spec;
    std::size_t k = 0;
    Fields fields(text, ',');
    for (std::string_view f; fields.next(f);) {
        if (k == 3 || f.empty())
            return Result<ColumnSpec>::fail("bad_columns", "--columns wants three comma-separated columns (I,J,K), got '" +
                                                               printable(text) + "'");
        spec[k++] = std::string(f);
    }
    if (k != 3)
        return Result<ColumnSpec>::fail("bad_columns",
                                        "--columns wants three comma-separated columns (I,J,K), got '" + printable(text) + "'");
    return spec;
}

// The size limits, before any parsing: "SOURCE:LINE: line is longer than ..." or "SOURCE:1: ...".
static Status check_bounds(std::string_view text, std::string_view source) {
    if (text.size() > kCsvMaxBytes)
        return csv_error(source, 1, "the file is larger than " + std::to_string(kCsvMaxBytes) + " bytes");
    int line = 1;
    for (std::size_t pos = 0; pos < text.size(); ++line) {
        std::size_t end = text.find('\n', pos);
        if (end == std::string_view::npos) end = text.size();
        if (end - pos > kCsvMaxLineBytes)
            return csv_error(source, line, "the line is longer than " + std::to_string(kCsvMaxLineBytes) + " bytes; not a CSV of samples");
        pos = end + 1;
    }
    return {};
}

Result<CsvSamples> read_csv_samples(std::string_view text, const CsvOptions& options) {
    if (Status s = check_bounds(text, options.source); !s) return s.error();
    Lines lines(text);
    std::string_view first;
    if (!lines.next(first)) return csv_error(options.source, std::max(1, lines.line_no()), "no samples in the file");
    const char sep = detect_separator(first);
    const int first_line = lines.line_no();
    std::vector<std::string_view> header = split(first, sep);
    const bool has_header = !is_all_numeric(header);

    std::string_view data_line = first;
    if (has_header && !lines.next(data_line))
        return csv_error(options.source, lines.line_no(), "no samples after the header");
    const std::vector<std::string_view> first_data = has_header ? split(data_line, sep) : header;
    const int time_col = has_header ? find_time_column(header) : -1;

    auto cols = choose_xyz(header, has_header, first_data, time_col, options, first_line);
    if (!cols) return cols.error();

    CsvSamples out;
    out.has_header = has_header;
    Plan plan;
    for (std::size_t k = 0; k < 3; ++k) {
        const int c = (*cols)[k];
        out.column_names[k] = (has_header && std::size_t(c) < header.size()) ? std::string(header[std::size_t(c)])
                                                                              : "column " + std::to_string(c + 1);
        plan.columns.push_back(c);
        plan.labels.push_back(printable(out.column_names[k]));
    }
    const bool keep_time = time_col >= 0 && std::find(cols->begin(), cols->end(), time_col) == cols->end();
    if (keep_time) {
        plan.columns.push_back(time_col);
        plan.labels.push_back(std::string(header[std::size_t(time_col)]));
    }

    const std::size_t estimate = lines.newline_count();
    out.xyz.reserve(estimate);
    out.line.reserve(estimate);
    if (keep_time) out.t.reserve(estimate);
    auto sink = [&](const std::array<double, 8>& row, int line) {
        out.xyz.emplace_back(row[0], row[1], row[2]);
        if (keep_time) out.t.push_back(row[3]);
        out.line.push_back(line);
    };
    if (Status s = parse_rows(lines, data_line, true, sep, plan, options.source, sink); !s) return s.error();
    return out;
}

Result<CsvSamples> read_csv_samples(std::istream& in, const CsvOptions& options) {
    std::string text;
    char chunk[65536];
    while (in.read(chunk, sizeof chunk) || in.gcount() > 0) {
        text.append(chunk, std::size_t(in.gcount()));
        if (text.size() > kCsvMaxBytes) return csv_error(options.source, 1, "the input is larger than " + std::to_string(kCsvMaxBytes) + " bytes");
    }
    if (in.bad()) return csv_error(options.source, 1, "read error");
    return read_csv_samples(std::string_view(text), options);
}

Result<CsvColumns> read_csv_columns(std::string_view text, std::span<const CsvColumnRequest> requests,
                                    std::string_view source) {
    if (requests.empty() || requests.size() > 8) return csv_error(source, 1, "between 1 and 8 columns can be read");
    if (Status s = check_bounds(text, source); !s) return s.error();
    Lines lines(text);
    std::string_view first;
    if (!lines.next(first)) return csv_error(source, std::max(1, lines.line_no()), "empty file");
    const char sep = detect_separator(first);
    const int header_line = lines.line_no();
    const std::vector<std::string_view> header = split(first, sep);
    if (is_all_numeric(header)) return csv_error(source, header_line, "a header line naming the columns is needed");

    CsvColumns out;
    Plan plan;
    std::vector<std::size_t> request_of_slot;
    for (std::size_t r = 0; r < requests.size(); ++r) {
        int c = -1;
        for (const std::string& name : requests[r].names)
            if (c < 0) c = find_column(header, name);
        out.present.push_back(c >= 0);
        if (c < 0) {
            if (requests[r].required)
                return csv_error(source, header_line,
                                 "no column named '" + (requests[r].names.empty() ? std::string("?") : requests[r].names[0]) +
                                     "' in the header");
            continue;
        }
        if (std::find(plan.columns.begin(), plan.columns.end(), c) != plan.columns.end())
            return csv_error(source, header_line, "column '" + std::string(header[std::size_t(c)]) + "' requested twice");
        plan.columns.push_back(c);
        plan.labels.push_back(std::string(header[std::size_t(c)]));
        request_of_slot.push_back(r);
    }
    out.values.resize(requests.size());
    if (plan.columns.empty()) return out;

    const std::size_t n = plan.columns.size();
    auto sink = [&](const std::array<double, 8>& row, int) {
        for (std::size_t k = 0; k < n; ++k) out.values[request_of_slot[k]].push_back(row[k]);
        ++out.rows;
    };
    if (Status s = parse_rows(lines, first, false, sep, plan, source, sink); !s) return s.error();
    return out;
}

}  // namespace magcal
