#include "fit/moment_accumulator.hpp"

#include <cmath>
#include <stdexcept>
#include <utility>

namespace magcal {

namespace {
template <std::size_t... I>
inline void add_products(double* sums, const double (&pxy)[5][5], const double* pz, std::index_sequence<I...>) {
    ((sums[I] += pxy[kMomentExponents[I].a][kMomentExponents[I].b] * pz[kMomentExponents[I].c]), ...);
}
}  // namespace

MomentAccumulator::MomentAccumulator(const Vec3& centre_uT, double scale_uT)
    : centre_(centre_uT), scale_(scale_uT), inv_scale_(1.0 / scale_uT) {
    if (!(scale_uT > 0.0) || !std::isfinite(scale_uT) || !centre_uT.allFinite())
        throw std::invalid_argument("MomentAccumulator: centre must be finite and scale > 0");
}

bool MomentAccumulator::accumulate(const Vec3& raw_uT, double weight) {
    if (!raw_uT.allFinite()) return false;
    const Vec3 y = (raw_uT - centre_) * inv_scale_;
    // Powers 0..4 of each coordinate; the weight rides on the x powers so each moment is one product.
    double px[5], py[5], pz[5];
    px[0] = weight;
    py[0] = pz[0] = 1.0;
    for (int k = 1; k < 5; ++k) {
        px[k] = px[k - 1] * y.x();
        py[k] = py[k - 1] * y.y();
        pz[k] = pz[k - 1] * y.z();
    }
    // x^a·y^b for a + b ≤ 4 once (15 products), then one multiply-add per moment, fully unrolled.
    double pxy[5][5];
    for (int a = 0; a <= 4; ++a)
        for (int b = 0; a + b <= 4; ++b) pxy[a][b] = px[a] * py[b];
    add_products(sums_.data(), pxy, pz, std::make_index_sequence<kMomentCount>{});
    count_ += weight > 0 ? 1 : -1;
    return true;
}

void MomentAccumulator::clear() {
    count_ = 0;
    sums_.fill(0.0);
}

Vec3 MomentAccumulator::mean_uT() const {
    if (count_ <= 0) return centre_;
    const double n = sums_[0];
    Vec3 m(moment(1, 0, 0), moment(0, 1, 0), moment(0, 0, 1));
    return centre_ + scale_ * m / n;
}

Mat3 MomentAccumulator::covariance_uT2() const {
    if (count_ <= 0) return Mat3::Zero();
    const double n = sums_[0];
    const Vec3 m = Vec3(moment(1, 0, 0), moment(0, 1, 0), moment(0, 0, 1)) / n;
    Mat3 s;
    s << moment(2, 0, 0), moment(1, 1, 0), moment(1, 0, 1),
         moment(1, 1, 0), moment(0, 2, 0), moment(0, 1, 1),
         moment(1, 0, 1), moment(0, 1, 1), moment(0, 0, 2);
    return (s / n - m * m.transpose()) * (scale_ * scale_);
}

MomentAccumulator MomentAccumulator::recentred(const Vec3& centre_uT, double scale_uT) const {
    // y' = α y + δ with α = scale/scale', δ = (centre − centre')/scale'; expand Π (α y_i + δ_i)^{a_i}.
    MomentAccumulator out(centre_uT, scale_uT);
    out.count_ = count_;
    const double alpha = scale_ / scale_uT;
    const Vec3 delta = (centre_ - centre_uT) / scale_uT;
    static constexpr double kBinomial[5][5] = {
        {1, 0, 0, 0, 0}, {1, 1, 0, 0, 0}, {1, 2, 1, 0, 0}, {1, 3, 3, 1, 0}, {1, 4, 6, 4, 1}};
    double pa[5], pd[3][5];
    pa[0] = 1.0;
    for (int i = 0; i < 3; ++i) pd[i][0] = 1.0;
    for (int k = 1; k < 5; ++k) {
        pa[k] = pa[k - 1] * alpha;
        for (int i = 0; i < 3; ++i) pd[i][k] = pd[i][k - 1] * delta[i];
    }
    for (int i = 0; i < kMomentCount; ++i) {
        const auto& e = kMomentExponents[i];
        double s = 0.0;
        for (int j1 = 0; j1 <= e.a; ++j1)
            for (int j2 = 0; j2 <= e.b; ++j2)
                for (int j3 = 0; j3 <= e.c; ++j3) {
                    const double coef = kBinomial[e.a][j1] * kBinomial[e.b][j2] * kBinomial[e.c][j3] *
                                        pa[j1 + j2 + j3] * pd[0][e.a - j1] * pd[1][e.b - j2] *
                                        pd[2][e.c - j3];
                    s += coef * sums_[moment_index(j1, j2, j3)];
                }
        out.sums_[i] = s;
    }
    return out;
}

MomentAccumulator& MomentAccumulator::operator+=(const MomentAccumulator& other) {
    const MomentAccumulator o = (other.centre_ == centre_ && other.scale_ == scale_)
                                    ? other
                                    : other.recentred(centre_, scale_);
    for (int i = 0; i < kMomentCount; ++i) sums_[i] += o.sums_[i];
    count_ += o.count_;
    return *this;
}

MomentAccumulator& MomentAccumulator::operator-=(const MomentAccumulator& other) {
    const MomentAccumulator o = (other.centre_ == centre_ && other.scale_ == scale_)
                                    ? other
                                    : other.recentred(centre_, scale_);
    for (int i = 0; i < kMomentCount; ++i) sums_[i] -= o.sums_[i];
    count_ -= o.count_;
    return *this;
}

}  // namespace magcal
