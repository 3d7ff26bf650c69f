#include "heading/alignment.hpp"

#include <Eigen/SVD>
#include "common/eigen_solvers.hpp"  // their solvers compiled once

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "heading/frames.hpp"

namespace magcal {
namespace {

Vec3 axis_of(const Mat3& r) {
    const Eigen::AngleAxisd aa(r);
    return aa.angle() > 1e-12 ? Vec3(aa.axis()) : Vec3(Vec3::UnitZ());
}

double median_of(std::vector<double>& v) {
    if (v.empty()) return 0.0;
    auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
    std::nth_element(v.begin(), mid, v.end());
    if (v.size() % 2 == 1) return *mid;
    return 0.5 * (*mid + *std::max_element(v.begin(), mid));
}

bool use(const std::vector<std::vector<char>>* valid, std::size_t t, std::size_t i) {
    return valid == nullptr || (*valid)[t][i] != 0;
}

std::string describe(std::size_t i, const SensorAlignment& a, double gross_deg) {
    char buf[320];
    if (!a.observable)
        std::snprintf(buf, sizeof buf,
                      "sensor %zu: alignment not observable (the sweep did not turn the platform enough)", i);
    else if (a.gross_error)
        std::snprintf(buf, sizeof buf,
                      "sensor %zu: rotated %.1f deg about (%.2f, %.2f, %.2f) relative to the array, more than "
                      "%.0f deg: its configured mounting is probably wrong; fix the mounting in its config "
                      "(not corrected automatically)",
                      i, a.angle_deg, a.axis.x(), a.axis.y(), a.axis.z(), gross_deg);
    else
        std::snprintf(buf, sizeof buf, "sensor %zu: rotated %.3f deg relative to the array (residual %.3f uT)", i,
                      a.angle_deg, a.rms_residual_uT);
    return buf;
}

}  // namespace

WahbaResult solve_wahba(const std::vector<Vec3>& v, const std::vector<Vec3>& r, const std::vector<double>* w,
                        double min_condition) {
    WahbaResult out;
    const std::size_t n = std::min(v.size(), r.size());
    Mat3 b = Mat3::Zero();
    double wsum = 0.0;
    for (std::size_t t = 0; t < n; ++t) {
        const double wt = w != nullptr ? (*w)[t] : 1.0;
        if (!(wt > 0) || !v[t].allFinite() || !r[t].allFinite()) continue;
        b += wt * r[t] * v[t].transpose();
        wsum += wt;
    }
    if (!(wsum > 0)) return out;
    Eigen::JacobiSVD<Mat3> svd(b, Eigen::ComputeFullU | Eigen::ComputeFullV);
    const double d = svd.matrixU().determinant() * svd.matrixV().determinant() < 0 ? -1.0 : 1.0;
    Mat3 dm = Mat3::Identity();
    dm(2, 2) = d;
    out.rotation = svd.matrixU() * dm * svd.matrixV().transpose();
    const Vec3 s = svd.singularValues();
    out.condition = s(0) > 0 ? (s(1) + d * s(2)) / s(0) : 0.0;
    out.observable = n >= 2 && out.condition >= min_condition;
    out.angle_deg = rotation_angle_deg(out.rotation);
    out.axis = axis_of(out.rotation);
    double e2 = 0.0;
    for (std::size_t t = 0; t < n; ++t) {
        const double wt = w != nullptr ? (*w)[t] : 1.0;
        if (!(wt > 0) || !v[t].allFinite() || !r[t].allFinite()) continue;
        e2 += wt * (r[t] - out.rotation * v[t]).squaredNorm();
    }
    out.rms_residual_uT = std::sqrt(e2 / wsum);
    return out;
}

AlignmentResult estimate_alignment(const std::vector<std::vector<Vec3>>& samples,
                                   const std::vector<std::vector<char>>* valid, const AlignmentOptions& o) {
    AlignmentResult out;
    const std::size_t nt = samples.size();
    const std::size_t ns = nt > 0 ? samples[0].size() : 0;
    out.sensors.resize(ns);
    if (ns < 2 || nt < 2) {
        out.message = "alignment needs at least two sensors and two samples";
        return out;
    }

    // Reference, first pass: coordinate-wise median over the sensors (robust to one wrong mounting).
    std::vector<Vec3> ref(nt, Vec3::Constant(std::nan("")));
    std::vector<double> buf;
    buf.reserve(ns);
    for (std::size_t t = 0; t < nt; ++t) {
        for (int axis = 0; axis < 3; ++axis) {
            buf.clear();
            for (std::size_t i = 0; i < ns; ++i)
                if (use(valid, t, i) && samples[t][i].allFinite()) buf.push_back(samples[t][i](axis));
            if (buf.size() >= 2) ref[t](axis) = median_of(buf);
        }
    }

    std::vector<Mat3> q(ns, Mat3::Identity());
    std::vector<char> gross(ns, 0), observable(ns, 0);
    std::vector<Vec3> v(nt), r(nt);
    std::vector<double> w(nt);
    auto solve_all = [&] {
        for (std::size_t i = 0; i < ns; ++i) {
            for (std::size_t t = 0; t < nt; ++t) {
                v[t] = samples[t][i];
                r[t] = ref[t];
                w[t] = use(valid, t, i) ? 1.0 : 0.0;
            }
            const WahbaResult wr = solve_wahba(v, r, &w, o.min_condition);
            q[i] = wr.rotation;
            observable[i] = wr.observable;
            gross[i] = wr.angle_deg > o.gross_error_deg;
        }
    };
    solve_all();

    for (int it = 0; it < o.iterations; ++it) {
        // Reference: mean of the aligned, non-gross, observable sensors.
        for (std::size_t t = 0; t < nt; ++t) {
            Vec3 sum = Vec3::Zero();
            int k = 0;
            for (std::size_t i = 0; i < ns; ++i) {
                if (gross[i] || !observable[i] || !use(valid, t, i) || !samples[t][i].allFinite()) continue;
                sum += q[i] * samples[t][i];
                ++k;
            }
            ref[t] = k > 0 ? Vec3(sum / k) : Vec3::Constant(std::nan(""));
        }
        solve_all();
    }

    // Remove the common rotation: chordal mean of the reference sensors' Q_i.
    Mat3 qsum = Mat3::Zero();
    for (std::size_t i = 0; i < ns; ++i)
        if (!gross[i] && observable[i]) {
            qsum += q[i];
            ++out.reference_sensors;
        }
    const Mat3 qmean = out.reference_sensors > 0 ? nearest_rotation(qsum) : Mat3::Identity();

    bool all_observable = true;
    for (std::size_t i = 0; i < ns; ++i) {
        SensorAlignment& a = out.sensors[i];
        a.rotation = qmean.transpose() * q[i];
        a.angle_deg = rotation_angle_deg(a.rotation);
        a.axis = axis_of(a.rotation);
        a.observable = observable[i];
        a.gross_error = a.observable && a.angle_deg > o.gross_error_deg;
        double e2 = 0.0;
        int k = 0;
        for (std::size_t t = 0; t < nt; ++t) {
            if (!use(valid, t, i) || !samples[t][i].allFinite() || !ref[t].allFinite()) continue;
            e2 += (qmean.transpose() * ref[t] - a.rotation * samples[t][i]).squaredNorm();
            ++k;
        }
        a.rms_residual_uT = k > 0 ? std::sqrt(e2 / k) : std::nan("");
        a.message = describe(i, a, o.gross_error_deg);
        all_observable = all_observable && a.observable;
    }
    out.ok = out.reference_sensors >= 2 && all_observable;
    int n_gross = 0;
    for (const auto& a : out.sensors) n_gross += a.gross_error ? 1 : 0;
    char buf2[200];
    std::snprintf(buf2, sizeof buf2, "%d of %zu sensors define the array frame; %d with a wrong mounting%s",
                  out.reference_sensors, ns, n_gross, all_observable ? "" : "; some alignments not observable");
    out.message = buf2;
    return out;
}

bool apply_alignment(const SensorAlignment& a, Mat3& alignment_out) {
    if (a.gross_error || !a.observable) return false;
    alignment_out = a.rotation;
    return true;
}

WahbaResult estimate_boresight(const std::vector<Vec3>& consensus, const std::vector<Quat>& attitude,
                               const Vec3& field_ned, double min_condition) {
    std::vector<Vec3> ref(std::min(consensus.size(), attitude.size()));
    for (std::size_t t = 0; t < ref.size(); ++t) ref[t] = attitude[t].toRotationMatrix().transpose() * field_ned;
    std::vector<Vec3> v(consensus.begin(), consensus.begin() + static_cast<std::ptrdiff_t>(ref.size()));
    return solve_wahba(v, ref, nullptr, min_condition);
}

}  // namespace magcal
