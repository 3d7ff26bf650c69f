// RateGate on a 10 Hz grid (period 100 ms): known answers in ms of a made-up clock.
#include <gtest/gtest.h>

#include <cstdint>

#include "rate_gate.hpp"

using magcald::bridge::RateGate;

namespace {
constexpr std::int64_t ms(std::int64_t v) { return v * 1'000'000; }
}  // namespace

TEST(RateGate, PeriodAndFirstBatch) {
    RateGate g(10.0);
    EXPECT_EQ(g.period_ns(), ms(100));
    EXPECT_TRUE(g.on_batch(ms(1000)));        // the first batch goes at once; the grid restarts there
    EXPECT_EQ(g.repeat_at(), ms(1150));       // due 1100, repeated half a period after
}

// Batches at 50 Hz through a 10 Hz gate: one in five goes out, the one within a quarter period of its slot.
TEST(RateGate, FasterBatchesAreThinnedToTheGrid) {
    RateGate g(10.0);
    ASSERT_TRUE(g.on_batch(ms(1000)));        // due now 1100
    EXPECT_FALSE(g.on_batch(ms(1020)));
    EXPECT_FALSE(g.on_batch(ms(1040)));
    EXPECT_FALSE(g.on_batch(ms(1060)));
    EXPECT_TRUE(g.on_batch(ms(1080)));        // 1080 + 25 >= 1100: this slot's batch; due 1200
    EXPECT_FALSE(g.on_batch(ms(1100)));
    EXPECT_FALSE(g.on_batch(ms(1174)));       // 1174 + 25 < 1200
    EXPECT_TRUE(g.on_batch(ms(1175)));        // exactly a quarter before
    int sent = 0;
    for (std::int64_t t = 1200; t < 2200; t += 20) sent += g.on_batch(ms(t));
    EXPECT_EQ(sent, 10);                      // 10 Hz over one second
}

// Batches at 2 Hz: the latest is repeated from half a period after each due slot, keeping 10 Hz.
TEST(RateGate, SlowerBatchesAreRepeated) {
    RateGate g(10.0);
    ASSERT_TRUE(g.on_batch(ms(1000)));        // due 1100
    EXPECT_FALSE(g.on_timer(ms(1149)));
    EXPECT_TRUE(g.on_timer(ms(1150)));        // due 1200, repeat at 1250
    EXPECT_EQ(g.repeat_at(), ms(1250));
    EXPECT_TRUE(g.on_timer(ms(1250)));
    EXPECT_EQ(g.repeat_at(), ms(1350));
}

// More than a period late: the grid restarts from now instead of sending a burst to catch up.
TEST(RateGate, FallingBehindRestartsTheGrid) {
    RateGate g(10.0);
    ASSERT_TRUE(g.on_batch(ms(1000)));        // due 1100
    EXPECT_TRUE(g.on_batch(ms(1600)));        // 1200 + 25 <= 1600: due becomes 1700
    EXPECT_EQ(g.repeat_at(), ms(1750));
    EXPECT_FALSE(g.on_batch(ms(1610)));       // no catch-up burst
    EXPECT_FALSE(g.on_timer(ms(1700)));
}
