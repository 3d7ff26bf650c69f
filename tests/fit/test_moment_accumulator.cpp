// Known answers for the streaming moments (als.md §2, §3.3): the 35 sums equal direct sums, remove()
// undoes add(), non-finite rows are refused, recentring and merging are exact re-expansions.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "fit/moment_accumulator.hpp"
#include "fit_test_support.hpp"

namespace magcal {
namespace {

double direct_moment(const std::vector<Vec3>& x, const Vec3& c, double scale, const MomentExponent& e) {
    double s = 0;
    for (const auto& p : x) {
        const Vec3 y = (p - c) / scale;
        s += std::pow(y.x(), e.a) * std::pow(y.y(), e.b) * std::pow(y.z(), e.c);
    }
    return s;
}

TEST(MomentAccumulator, ExponentTableHas35DistinctEntriesOfDegreeAtMost4) {
    // Known answer: 35 = C(7,3) monomials of degree ≤ 4 in 3 variables, each indexed once.
    for (int i = 0; i < kMomentCount; ++i) {
        const auto& e = kMomentExponents[i];
        EXPECT_LE(e.a + e.b + e.c, 4);
        EXPECT_EQ(moment_index(e.a, e.b, e.c), i);
    }
}

TEST(MomentAccumulator, SumsEqualDirectSums) {
    // Known answer: S(a,b,c) = Σ y1^a y2^b y3^c with y = (x − centre)/scale.
    std::mt19937_64 rng(1);
    const auto x = test::synth(rng, 300, 1.0);
    const Vec3 c(3, 40, -20);
    MomentAccumulator acc(c, 55.0);
    for (const auto& p : x) EXPECT_TRUE(acc.add(p));
    EXPECT_EQ(acc.count(), 300);
    for (const auto& e : kMomentExponents) {
        const double want = direct_moment(x, c, 55.0, e);
        EXPECT_NEAR(acc.moment(e.a, e.b, e.c), want, 1e-11 * (1 + std::abs(want)));
    }
}

TEST(MomentAccumulator, RemoveUndoesAdd) {
    // Known answer: adding 100 samples then removing 40 of them leaves the sums of the other 60.
    std::mt19937_64 rng(2);
    const auto x = test::synth(rng, 100, 1.0);
    MomentAccumulator all(test::table3_b(), 56.0), kept(test::table3_b(), 56.0);
    for (const auto& p : x) all.add(p);
    for (int i = 0; i < 100; ++i)
        if (i % 5 < 3) kept.add(x[i]);
        else all.remove(x[i]);
    EXPECT_EQ(all.count(), kept.count());
    for (int i = 0; i < kMomentCount; ++i) EXPECT_NEAR(all.sums()[i], kept.sums()[i], 1e-12 * 100);
}

TEST(MomentAccumulator, RefusesNonFiniteRows) {
    // Known answer: NaN / ±inf rows are refused (add returns false) and change nothing.
    MomentAccumulator acc;
    const double nan = std::numeric_limits<double>::quiet_NaN();
    const double inf = std::numeric_limits<double>::infinity();
    EXPECT_FALSE(acc.add(Vec3(nan, 0, 0)));
    EXPECT_FALSE(acc.add(Vec3(0, inf, 0)));
    EXPECT_FALSE(acc.add(Vec3(0, 0, -inf)));
    EXPECT_EQ(acc.count(), 0);
    for (double s : acc.sums()) EXPECT_EQ(s, 0.0);
    EXPECT_THROW(MomentAccumulator(Vec3::Zero(), 0.0), std::invalid_argument);
}

TEST(MomentAccumulator, RecentredEqualsAccumulatingAboutTheNewCentre) {
    // Known answer: moments re-expanded about (c', scale') equal those accumulated there directly.
    std::mt19937_64 rng(3);
    const auto x = test::synth(rng, 500, 0.4);
    MomentAccumulator a(Vec3::Zero(), 30.0), b(Vec3(4, 44, -28), 57.0);
    for (const auto& p : x) {
        a.add(p);
        b.add(p);
    }
    const auto r = a.recentred(b.centre_uT(), b.scale_uT());
    for (int i = 0; i < kMomentCount; ++i) EXPECT_NEAR(r.sums()[i], b.sums()[i], 1e-10 * (1 + std::abs(b.sums()[i])));
    EXPECT_NEAR((a.mean_uT() - b.mean_uT()).norm(), 0.0, 1e-11);
    EXPECT_NEAR((a.covariance_uT2() - b.covariance_uT2()).norm(), 0.0, 1e-9);
}

TEST(MomentAccumulator, MergeOfDifferentCentresEqualsOneAccumulator) {
    // Known answer: (first half about c1) += (second half about c2) equals all samples about c1.
    std::mt19937_64 rng(4);
    const auto x = test::synth(rng, 400, 0.4);
    MomentAccumulator h1(Vec3(1, 2, 3), 50.0), h2(Vec3(-5, 40, 0), 70.0), all(Vec3(1, 2, 3), 50.0);
    for (int i = 0; i < 400; ++i) {
        (i < 200 ? h1 : h2).add(x[i]);
        all.add(x[i]);
    }
    h1 += h2;
    EXPECT_EQ(h1.count(), 400);
    for (int i = 0; i < kMomentCount; ++i) EXPECT_NEAR(h1.sums()[i], all.sums()[i], 1e-10 * (1 + std::abs(all.sums()[i])));
}

}  // namespace
}  // namespace magcal
