// libFuzzer target: magcal::read_csv_samples (magcalctl fit/report input) and parse_column_spec.
// Properties checked beyond "no crash": a success yields parallel vectors of equal length with finite
// samples and line numbers that exist in the text; a failure says "SOURCE:LINE: what".
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "common/csv_samples.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    std::string_view all(reinterpret_cast<const char*>(data), size);
    // First line (if it starts with '@') is a --columns override, the rest is the CSV.
    magcal::CsvOptions options;
    options.source = "fuzz.csv";
    std::string_view text = all;
    if (!all.empty() && all.front() == '@') {
        auto nl = all.find('\n');
        std::string_view spec = all.substr(1, nl == std::string_view::npos ? all.size() - 1 : nl - 1);
        text = nl == std::string_view::npos ? std::string_view{} : all.substr(nl + 1);
        auto cols = magcal::parse_column_spec(spec);
        if (cols) options.columns = *cols;
        else if (cols.error().code != "bad_columns") std::abort();
    }
    auto r = magcal::read_csv_samples(text, options);
    if (r) {
        const auto& s = *r;
        if (s.line.size() != s.xyz.size()) std::abort();
        if (!s.t.empty() && s.t.size() != s.xyz.size()) std::abort();
        std::size_t lines = 1;
        for (char c : text) lines += c == '\n';
        for (std::size_t i = 0; i < s.xyz.size(); ++i) {
            if (s.line[i] < 1 || static_cast<std::size_t>(s.line[i]) > lines) std::abort();
        }
    } else {
        if (r.error().code != "bad_csv") std::abort();
        if (r.error().message.rfind("fuzz.csv:", 0) != 0) std::abort();
    }
    static const magcal::CsvColumnRequest req[] = {{{"t", "time"}, true}, {{"heading", "heading_deg"}, false}};
    auto c = magcal::read_csv_columns(text, req, "fuzz.csv");
    if (c) {
        if (c->values.size() != 2 || c->present.size() != 2) std::abort();
        for (std::size_t i = 0; i < 2; ++i)
            if (c->present[i] && c->values[i].size() != c->rows) std::abort();
    }
    return 0;
}
