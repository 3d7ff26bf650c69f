// The CSV sample reader (lib/common/csv_samples): column choice, comments, errors with line numbers.
#include <gtest/gtest.h>

#include <sstream>
#include <string>

#include "common/csv_samples.hpp"

using magcal::CsvOptions;
using magcal::read_csv_samples;

namespace {
CsvOptions named(const char* source) {
    CsvOptions o;
    o.source = source;
    return o;
}
}  // namespace

// Known answer: a header x,y,z in another order picks columns by name, time kept.
TEST(CsvSamples, PicksNamedColumnsAndTime) {
    auto r = read_csv_samples("time,Z,y,X\n0.0,3,2,1\n0.5,6,5,4\n");
    ASSERT_TRUE(r.ok()) << r.error().message;
    ASSERT_EQ(r->xyz.size(), 2u);
    EXPECT_EQ(r->xyz[0], magcal::Vec3(1, 2, 3));
    EXPECT_EQ(r->xyz[1], magcal::Vec3(4, 5, 6));
    ASSERT_EQ(r->t.size(), 2u);
    EXPECT_DOUBLE_EQ(r->t[1], 0.5);
    EXPECT_TRUE(r->has_header);
    EXPECT_EQ(r->column_names[0], "X");
}

// Known answer: mx,my,mz names (any case) are found; other columns ignored even if not numeric.
TEST(CsvSamples, PicksMxMyMz) {
    auto r = read_csv_samples("sensor,MX,mY,mz\ns00,1.5,-2.5,3e1\n");
    ASSERT_TRUE(r.ok()) << r.error().message;
    EXPECT_EQ(r->xyz[0], magcal::Vec3(1.5, -2.5, 30.0));
    EXPECT_TRUE(r->t.empty());
}

// Known answer: without a header, the first three columns; comments, blanks, CRLF and '+' accepted.
TEST(CsvSamples, NoHeaderCommentsBlanksCrlf) {
    auto r = read_csv_samples("# recorded by hand\r\n\r\n1,2,3,99\r\n  +4 , 5 ,6 # trailing\r\n");
    ASSERT_TRUE(r.ok()) << r.error().message;
    ASSERT_EQ(r->xyz.size(), 2u);
    EXPECT_EQ(r->xyz[1], magcal::Vec3(4, 5, 6));
    EXPECT_FALSE(r->has_header);
    EXPECT_EQ(r->line[0], 3);
    EXPECT_EQ(r->line[1], 4);
}

// Known answer: header names that are not x,y,z -> first three numeric columns, skipping time and text.
TEST(CsvSamples, FirstThreeNumericColumns) {
    auto r = read_csv_samples("t,name,a,b,c,d\n0,s1,10,20,30,40\n");
    ASSERT_TRUE(r.ok()) << r.error().message;
    EXPECT_EQ(r->xyz[0], magcal::Vec3(10, 20, 30));
    EXPECT_EQ(r->t.size(), 1u);
}

// Known answer: whitespace- and semicolon-separated files work the same.
TEST(CsvSamples, OtherSeparators) {
    auto a = read_csv_samples("1 2\t3\n4  5 6\n");
    ASSERT_TRUE(a.ok()) << a.error().message;
    EXPECT_EQ(a->xyz[1], magcal::Vec3(4, 5, 6));
    auto b = read_csv_samples("x;y;z\n1;2;3\n");
    ASSERT_TRUE(b.ok()) << b.error().message;
    EXPECT_EQ(b->xyz[0], magcal::Vec3(1, 2, 3));
}

// Known answer: --columns by 1-based number and by name override the x,y,z header.
TEST(CsvSamples, ColumnOverride) {
    CsvOptions o;
    o.columns = magcal::ColumnSpec{"4", "3", "2"};
    auto r = read_csv_samples("x,y,z,w\n1,2,3,4\n", o);
    ASSERT_TRUE(r.ok()) << r.error().message;
    EXPECT_EQ(r->xyz[0], magcal::Vec3(4, 3, 2));
    o.columns = magcal::ColumnSpec{"w", "x", "Y"};
    r = read_csv_samples("x,y,z,w\n1,2,3,4\n", o);
    ASSERT_TRUE(r.ok()) << r.error().message;
    EXPECT_EQ(r->xyz[0], magcal::Vec3(4, 1, 2));

    auto spec = magcal::parse_column_spec("mag_x, mag_y ,3");
    ASSERT_TRUE(spec.ok());
    EXPECT_EQ((*spec)[1], "mag_y");
    EXPECT_FALSE(magcal::parse_column_spec("1,2").ok());
    EXPECT_FALSE(magcal::parse_column_spec("1,2,3,4").ok());
    EXPECT_FALSE(magcal::parse_column_spec("1,,3").ok());
}

// Known answer: each error names the file and the offending line.
TEST(CsvSamples, ErrorsCarryFileAndLine) {
    auto bad = read_csv_samples("x,y,z\n1,2,3\n# note\n4,abc,6\n", named("sweep.csv"));
    ASSERT_FALSE(bad.ok());
    EXPECT_EQ(bad.error().code, "bad_csv");
    EXPECT_EQ(bad.error().message, "sweep.csv:4: column 'y' is not a number: 'abc'");

    auto short_row = read_csv_samples("1,2,3\n4,5\n", named("f.csv"));
    ASSERT_FALSE(short_row.ok());
    EXPECT_EQ(short_row.error().message.rfind("f.csv:2: only 2 fields", 0), 0u) << short_row.error().message;

    auto nan = read_csv_samples("1,2,3\nnan,5,6\n", named("f.csv"));
    ASSERT_FALSE(nan.ok());
    EXPECT_EQ(nan.error().message, "f.csv:2: column 'column 1' is not finite: 'nan'");

    auto empty = read_csv_samples("# nothing\n\n", named("e.csv"));
    ASSERT_FALSE(empty.ok());
    EXPECT_EQ(empty.error().message, "e.csv:2: no samples in the file");

    auto header_only = read_csv_samples("x,y,z\n", named("h.csv"));
    ASSERT_FALSE(header_only.ok());
    EXPECT_EQ(header_only.error().message, "h.csv:1: no samples after the header");

    CsvOptions o = named("c.csv");
    o.columns = magcal::ColumnSpec{"a", "b", "q"};
    auto missing = read_csv_samples("# c\na,b,c\n1,2,3\n", o);
    ASSERT_FALSE(missing.ok());
    EXPECT_EQ(missing.error().message, "c.csv:2: no column named 'q' in the header");

    o.columns = magcal::ColumnSpec{"1", "1", "2"};
    EXPECT_FALSE(read_csv_samples("1,2,3\n", o).ok());
    EXPECT_FALSE(read_csv_samples("a,b\n1,2\n").ok());  // two numeric columns only
}

// Known answer: binary garbage gives an error (or samples), never a crash; the message is printable.
TEST(CsvSamples, GarbageIsAnError) {
    std::string junk;
    for (int i = 0; i < 4096; ++i) junk += char((i * 7919) % 256);
    auto r = read_csv_samples(junk, named("junk.bin"));
    ASSERT_FALSE(r.ok());
    for (char c : r.error().message) EXPECT_TRUE(c >= 0x20 && c < 0x7f);
}

// Known answer: an istream gives the same as the text; 100 000 rows keep their count and last value.
TEST(CsvSamples, StreamAndManyRows) {
    std::string text = "t,x,y,z\n";
    for (int i = 0; i < 100000; ++i)
        text += std::to_string(i * 0.02) + "," + std::to_string(i % 97) + ",-1.25," + std::to_string(i) + "\n";
    std::istringstream in(text);
    auto r = read_csv_samples(in);
    ASSERT_TRUE(r.ok()) << r.error().message;
    ASSERT_EQ(r->xyz.size(), 100000u);
    EXPECT_EQ(r->xyz.back(), magcal::Vec3(99999 % 97, -1.25, 99999));
    EXPECT_EQ(r->line.back(), 100001);
}

// Known answer: the generic column reader finds optional and required columns by alias.
TEST(CsvColumns, ReadsNamedColumns) {
    std::vector<magcal::CsvColumnRequest> req{{{"t", "time"}, true}, {{"heading_deg", "heading"}, true}, {{"pitch"}, false}};
    auto r = magcal::read_csv_columns("Time,label,Heading\n0,a,10\n1,b,350.5\n", req, "h.csv");
    ASSERT_TRUE(r.ok()) << r.error().message;
    EXPECT_EQ(r->rows, 2u);
    EXPECT_DOUBLE_EQ(r->values[1][1], 350.5);
    EXPECT_FALSE(r->present[2]);
    auto missing = magcal::read_csv_columns("a,b\n1,2\n", req, "h.csv");
    ASSERT_FALSE(missing.ok());
    EXPECT_EQ(missing.error().message, "h.csv:1: no column named 't' in the header");
}

// Known answer: thousands of random byte mutations of a valid file either parse into consistent
// columns (one line number per sample, times for all or none) or give a printable "SOURCE:LINE:" error.
TEST(CsvSamples, RandomMutationsNeverBreakTheContract) {
    const std::string valid = "# header follows\nt,x,y,z\n0.0,1.5,-2,3e1\n0.1,4,5,6 # c\n\n0.2,-7,8.25,+9\n";
    std::uint32_t state = 12345;
    auto next = [&] { return state = state * 1664525u + 1013904223u; };
    int parsed = 0, failed = 0;
    for (int i = 0; i < 5000; ++i) {
        std::string text = valid;
        const int edits = 1 + int(next() % 4);
        for (int e = 0; e < edits; ++e) {
            const std::size_t pos = next() % text.size();
            switch (next() % 3) {
                case 0: text[pos] = char(next() % 256); break;
                case 1: text.erase(pos, 1); break;
                default: text.insert(pos, 1, ",;#\n\t .e-+0"[next() % 12]); break;
            }
        }
        auto r = read_csv_samples(text, named("m.csv"));
        if (r.ok()) {
            ++parsed;
            EXPECT_EQ(r->xyz.size(), r->line.size());
            EXPECT_TRUE(r->t.empty() || r->t.size() == r->xyz.size());
            for (const auto& v : r->xyz) EXPECT_TRUE(v.allFinite());
        } else {
            ++failed;
            EXPECT_EQ(r.error().message.rfind("m.csv:", 0), 0u);
            for (char c : r.error().message) EXPECT_TRUE(c >= 0x20 && c < 0x7f) << r.error().message;
        }
    }
    EXPECT_GT(parsed, 100);  // both outcomes occur: the test exercises both paths
    EXPECT_GT(failed, 100);
}

// Size bounds (RELIABILITY.md, "Limits"): a line longer than kCsvMaxLineBytes or a text beyond
// kCsvMaxBytes is refused with its line number, from text and from a stream alike.
TEST(CsvSamples, ALineLongerThanTheLimitIsRefusedWithItsLineNumber) {
    const std::string ok_line = "1,2,3\n";
    std::string text = ok_line + ok_line + std::string(magcal::kCsvMaxLineBytes + 1, '7') + "\n" + ok_line;
    auto r = magcal::read_csv_samples(text, named("long.csv"));
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, "bad_csv");
    EXPECT_EQ(r.error().message, "long.csv:3: the line is longer than 4096 bytes; not a CSV of samples");
    // A line of exactly the limit is a line (here not a number, so refused for that, not its size).
    std::string at_limit = ok_line + "1,2," + std::string(magcal::kCsvMaxLineBytes - 4, '3') + "\n";
    auto r2 = magcal::read_csv_samples(at_limit, named("edge.csv"));
    if (!r2) {
        EXPECT_EQ(r2.error().message.find("longer than"), std::string::npos) << r2.error().message;
    }
}

TEST(CsvSamples, AStreamBeyondTheFileLimitStopsThere) {
    std::istringstream in(std::string(magcal::kCsvMaxBytes + 10, '\n'));
    auto r = magcal::read_csv_samples(in, named("big.csv"));
    ASSERT_FALSE(r);
    EXPECT_NE(r.error().message.find("larger than 67108864 bytes"), std::string::npos) << r.error().message;
}
