// The report's figures (report.hpp): each one an SVG drawn from the samples and the calibration.
#include <Eigen/Cholesky>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>

#include "common/angles.hpp"
#include "report/report.hpp"
#include "report/svg.hpp"

namespace magcal::report {
namespace {

constexpr const char* kRawColour = "#4a6fa5";
constexpr const char* kCalColour = "#2e8b57";
constexpr const char* kSphereStyle = "fill:none;stroke:#d2691e;stroke-width:1.5;stroke-dasharray:5 3";
constexpr const char* kFitStyle = "fill:none;stroke:#b22222;stroke-width:1.2";

std::size_t stride_for(std::size_t n, std::size_t max_points) {
    return max_points == 0 ? 1 : std::max<std::size_t>(1, (n + max_points - 1) / max_points);
}

double field_norm_of(const SensorReport& s) {
    return s.field_norm_uT > 0 ? s.field_norm_uT : s.calibration.field_norm_uT;
}

// Projection of the fitted ellipsoid {b + A·Hm·u : ‖u‖ = 1} onto axes (i, j): an ellipse with
// covariance-like matrix P A Aᵀ Pᵀ, drawn through its Cholesky factor.
std::vector<double> ellipse_outline(const Axes& ax, const Calibration& c, double hm, int i, int j) {
    const Mat3 A = c.distortion();
    const Mat3 AAt = A * A.transpose();
    Eigen::Matrix2d m;
    m << AAt(i, i), AAt(i, j), AAt(j, i), AAt(j, j);
    Eigen::LLT<Eigen::Matrix2d> llt(m);
    std::vector<double> xy;
    if (llt.info() != Eigen::Success || !(hm > 0)) return xy;
    const Eigen::Matrix2d L = llt.matrixL();
    for (int k = 0; k <= 96; ++k) {
        const double th = 2 * std::numbers::pi * k / 96;
        const Eigen::Vector2d p = Eigen::Vector2d(c.bias_uT[i], c.bias_uT[j]) + hm * L * Eigen::Vector2d(std::cos(th), std::sin(th));
        xy.push_back(ax.px(p.x()));
        xy.push_back(ax.py(p.y()));
    }
    return xy;
}

Figure projections(const SensorReport& s, std::size_t max_points) {
    const double hm = field_norm_of(s);
    std::vector<Vec3> cal;
    cal.reserve(s.raw_uT.size());
    for (const Vec3& r : s.raw_uT) cal.push_back(s.calibration.apply(r));

    double raw_extent = hm, cal_extent = hm;
    for (const Vec3& r : s.raw_uT) raw_extent = std::max(raw_extent, r.cwiseAbs().maxCoeff());
    for (const Vec3& h : cal) cal_extent = std::max(cal_extent, h.cwiseAbs().maxCoeff());
    raw_extent = std::max(raw_extent * 1.08, 1e-6);
    cal_extent = std::max(cal_extent * 1.15, 1e-6);

    const double panel = 250, gap = 60, left = 60, top = 40;
    Svg svg(left + 3 * panel + 2 * gap + 20, top + 2 * panel + gap + 80);
    constexpr std::array<std::array<int, 2>, 3> planes{{{0, 1}, {0, 2}, {1, 2}}};
    constexpr std::array<const char*, 3> names{"x", "y", "z"};
    const std::size_t stride = stride_for(s.raw_uT.size(), max_points);
    for (int row = 0; row < 2; ++row) {
        const bool raw = row == 0;
        const double e = raw ? raw_extent : cal_extent;
        const std::vector<Vec3>& pts = raw ? s.raw_uT : cal;
        for (int p = 0; p < 3; ++p) {
            const auto [i, j] = planes[std::size_t(p)];
            Axes ax{left + p * (panel + gap), top + row * (panel + gap), panel, panel, -e, e, -e, e};
            const std::string title = std::string(raw ? "raw " : "calibrated ") + names[std::size_t(i)] + "–" + names[std::size_t(j)];
            ax.draw(svg, std::string(names[std::size_t(i)]) + " (µT)", std::string(names[std::size_t(j)]) + " (µT)", title);
            std::vector<double> xy;
            for (std::size_t k = 0; k < pts.size(); k += stride) {
                const double x = pts[k][i], y = pts[k][j];
                if (!ax.inside(x, y)) continue;
                xy.push_back(ax.px(x));
                xy.push_back(ax.py(y));
            }
            svg.dots(xy, 1.3, raw ? kRawColour : kCalColour);
            if (hm > 0) svg.circle(ax.px(0), ax.py(0), hm / (2 * e) * panel, kSphereStyle);
            if (raw) {
                svg.begin_clip(ax.left, ax.top, ax.width, ax.height);
                svg.polyline(ellipse_outline(ax, s.calibration, hm, i, j), kFitStyle);
                svg.end_clip();
            }
        }
    }
    const double ly = top + 2 * panel + gap + 60;  // below the bottom row's axis labels
    svg.text(left, ly, "dashed: reference sphere ‖h‖ = Hm = " + fmt(hm, 2) + " µT;  red: fitted ellipsoid;  blue: raw;  green: calibrated", "start", 12);
    Figure f;
    f.name = "projections";
    f.title = "Samples against the reference sphere";
    f.caption = "Raw samples (top) lie on an offset, tilted ellipsoid; the calibrated ones (bottom) lie on the sphere of radius Hm. "
                "Three orthogonal projections; " + std::to_string((s.raw_uT.size() + stride - 1) / stride) + " of " +
                std::to_string(s.raw_uT.size()) + " samples drawn.";
    f.svg = svg.finish(f.title);
    return f;
}

void histogram_panel(Svg& svg, const Axes& box, const std::vector<double>& values, const char* colour,
                     const std::string& title) {
    Axes ax = box;
    if (values.empty()) {
        ax.draw(svg, "‖h‖ − Hm (µT)", "samples", title);
        return;
    }
    auto [mn, mx] = std::minmax_element(values.begin(), values.end());
    double lo = *mn, hi = *mx;
    if (hi - lo < 1e-9) {
        lo -= 0.5;
        hi += 0.5;
    }
    constexpr int kBins = 40;
    const double width = (hi - lo) / kBins;
    std::array<std::size_t, kBins> counts{};
    for (double v : values) counts[std::size_t(std::clamp(int((v - lo) / width), 0, kBins - 1))]++;
    const std::size_t top = *std::max_element(counts.begin(), counts.end());
    ax.xmin = lo;
    ax.xmax = hi;
    ax.ymin = 0;
    ax.ymax = double(top) * 1.1;
    ax.draw(svg, "‖h‖ − Hm (µT)", "samples", title);
    for (int b = 0; b < kBins; ++b) {
        if (counts[std::size_t(b)] == 0) continue;
        const double x0 = ax.px(lo + b * width), x1 = ax.px(lo + (b + 1) * width);
        const double y = ax.py(double(counts[std::size_t(b)]));
        svg.rect(x0, y, std::max(0.5, x1 - x0 - 0.5), ax.top + ax.height - y, std::string("fill:") + colour + ";stroke:none");
    }
    if (lo < 0 && hi > 0) svg.line(ax.px(0), ax.top, ax.px(0), ax.top + ax.height, "stroke:#333;stroke-width:1;stroke-dasharray:3 3");
}

Figure norm_error(const SensorReport& s) {
    const double hm = field_norm_of(s);
    std::vector<double> before, after;
    before.reserve(s.raw_uT.size());
    after.reserve(s.raw_uT.size());
    for (const Vec3& r : s.raw_uT) {
        before.push_back(r.norm() - hm);
        after.push_back(s.calibration.apply(r).norm() - hm);
    }
    std::vector<Vec3> cal;
    for (const Vec3& r : s.raw_uT) cal.push_back(s.calibration.apply(r));
    const NormStats b = norm_error_stats(s.raw_uT, hm), a = norm_error_stats(cal, hm);

    const double panel_w = 380, panel_h = 240, left = 70, top = 40, gap = 90;
    Svg svg(left + 2 * panel_w + gap + 20, top + panel_h + 60);
    histogram_panel(svg, Axes{left, top, panel_w, panel_h}, before, kRawColour,
                    "before: RMS " + fmt(b.rms, 2) + " µT, mean " + fmt(b.mean, 2) + " µT");
    histogram_panel(svg, Axes{left + panel_w + gap, top, panel_w, panel_h}, after, kCalColour,
                    "after: RMS " + fmt(a.rms, 3) + " µT, mean " + fmt(a.mean, 3) + " µT");
    Figure f;
    f.name = "norm_error";
    f.title = "Field-norm error ‖h‖ − Hm";
    f.caption = "Histogram of the field norm minus Hm = " + fmt(hm, 2) +
                " µT, raw (left, own scale) and calibrated (right, own scale). A good calibration leaves a narrow peak at 0 "
                "whose width is the sensor noise.";
    f.svg = svg.finish(f.title);
    return f;
}

Figure coverage(const SensorReport& s, std::size_t max_points) {
    std::vector<Vec3> cal;
    cal.reserve(s.raw_uT.size());
    for (const Vec3& r : s.raw_uT) cal.push_back(s.calibration.apply(r));
    constexpr int kLon = 24, kLat = 12;
    std::array<std::array<std::size_t, kLon>, kLat> cells{};
    for (const Vec3& h : cal) {
        const double n = h.norm();
        if (!(n > 0)) continue;
        const double az = std::atan2(h.y(), h.x());           // −π..π
        const double sl = std::clamp(h.z() / n, -1.0, 1.0);  // sin(elevation): equal-area in this coordinate
        const int i = std::clamp(int((az + std::numbers::pi) / (2 * std::numbers::pi) * kLon), 0, kLon - 1);
        const int j = std::clamp(int((sl + 1) / 2 * kLat), 0, kLat - 1);
        cells[std::size_t(j)][std::size_t(i)]++;
    }
    const double cov = equal_area_coverage(cal, kLon, kLat);
    const double w = 2 * std::numbers::pi * 110, h = 2 * 110, left = 60, top = 40;
    Svg svg(left + w + 30, top + h + 70);
    Axes ax{left, top, w, h, -180, 180, -1, 1};
    ax.draw(svg, "azimuth atan2(y, x) (degrees)", "sin(elevation) = z/‖h‖",
            "calibrated directions, equal-area map: " + fmt(100 * cov, 0) + "% of cells hit");
    for (int j = 0; j < kLat; ++j)
        for (int i = 0; i < kLon; ++i) {
            const double x0 = ax.px(-180 + 360.0 * i / kLon), x1 = ax.px(-180 + 360.0 * (i + 1) / kLon);
            const double y1 = ax.py(-1 + 2.0 * j / kLat), y0 = ax.py(-1 + 2.0 * (j + 1) / kLat);
            const bool hit = cells[std::size_t(j)][std::size_t(i)] > 0;
            svg.rect(x0, y0, x1 - x0, y1 - y0,
                     hit ? "fill:#cdebd6;stroke:#fff;stroke-width:0.5" : "fill:#f6d3d3;stroke:#fff;stroke-width:0.5");
        }
    std::vector<double> xy;
    const std::size_t stride = stride_for(cal.size(), max_points);
    for (std::size_t k = 0; k < cal.size(); k += stride) {
        const double n = cal[k].norm();
        if (!(n > 0)) continue;
        xy.push_back(ax.px(std::atan2(cal[k].y(), cal[k].x()) * 180 / std::numbers::pi));
        xy.push_back(ax.py(std::clamp(cal[k].z() / n, -1.0, 1.0)));
    }
    svg.dots(xy, 1.1, kCalColour);
    svg.text(left, top + h + 50, "green cells: directions sampled; red cells: not sampled (turn the sensor so its field points there)",
             "start", 12);
    Figure f;
    f.name = "coverage";
    f.title = "Coverage of the sphere";
    f.caption = "Each cell has the same area on the sphere (Lambert cylindrical projection, " + std::to_string(kLon) + "×" +
                std::to_string(kLat) + " cells), so the fraction of green cells is the fraction of directions covered.";
    f.svg = svg.finish(f.title);
    return f;
}

double rms(const std::vector<double>& v) {
    double s = 0;
    for (double x : v) s += x * x;
    return v.empty() ? 0.0 : std::sqrt(s / double(v.size()));
}

Figure heading(const HeadingTrace& tr, std::size_t max_points) {
    const std::size_t n = std::min({tr.t_s.size(), tr.error_before_deg.size(), tr.error_after_deg.size()});
    double tmin = n ? tr.t_s.front() : 0, tmax = n ? tr.t_s.front() : 1, emax = 1;
    for (std::size_t k = 0; k < n; ++k) {
        tmin = std::min(tmin, tr.t_s[k]);
        tmax = std::max(tmax, tr.t_s[k]);
        emax = std::max({emax, std::abs(tr.error_before_deg[k]), std::abs(tr.error_after_deg[k])});
    }
    if (tmax <= tmin) tmax = tmin + 1;
    emax = std::min(180.0, emax * 1.1);
    const double w = 800, h = 280, left = 70, top = 40;
    Svg svg(left + w + 30, top + h + 70);
    Axes ax{left, top, w, h, tmin, tmax, -emax, emax};
    const double rb = rms(tr.error_before_deg), ra = rms(tr.error_after_deg);
    ax.draw(svg, "time (s)", "heading error (degrees)",
            "heading error: before RMS " + fmt(rb, 2) + "°, after RMS " + fmt(ra, 2) + "°");
    const std::size_t stride = stride_for(n, max_points);
    for (int which = 0; which < 2; ++which) {
        const std::vector<double>& e = which == 0 ? tr.error_before_deg : tr.error_after_deg;
        const std::string style = std::string("fill:none;stroke-width:1.3;stroke:") + (which == 0 ? "#c0392b" : kCalColour);
        std::vector<double> xy;
        for (std::size_t k = 0; k < n; k += stride) {
            // A wrap from +180° to −180° is not a swing across the plot: start a new line there.
            if (k >= stride && std::abs(e[k] - e[k - stride]) > 180.0) {
                svg.polyline(xy, style);
                xy.clear();
            }
            xy.push_back(ax.px(tr.t_s[k]));
            xy.push_back(ax.py(e[k]));
        }
        svg.polyline(xy, style);
    }
    svg.text(left, top + h + 50, "red: from raw samples; green: from calibrated samples", "start", 12);
    Figure f;
    f.name = "heading";
    f.title = "Heading error over time";
    f.caption = "Heading minus the reference heading. " + tr.note;
    f.svg = svg.finish(f.title);
    return f;
}

// The deviation card: the 15° bins before (red) and after (green), each with its Smith curve dashed.
Figure deviation(const DeviationTable& t, const std::string& note) {
    double ymax = 1;
    for (int i = 0; i < kDeviationBins; ++i)
        for (double v : {t.before_deg[size_t(i)], t.after_deg[size_t(i)]})
            if (std::isfinite(v)) ymax = std::max(ymax, std::abs(v));
    ymax = std::min(180.0, ymax * 1.1);
    const double w = 800, h = 280, left = 70, top = 40;
    Svg svg(left + w + 30, top + h + 70);
    Axes ax{left, top, w, h, 0, 360, -ymax, ymax};
    auto max_text = [](double m) { return std::isfinite(m) ? fmt(m, 2) + "°" : std::string("unknown"); };
    ax.draw(svg, "heading (degrees)", "deviation (degrees)",
            "deviation: before max " + max_text(t.max_before_deg) + ", after max " + max_text(t.max_after_deg));
    for (int which = 0; which < 2; ++which) {
        const auto& bins = which == 0 ? t.before_deg : t.after_deg;
        const SmithCoefficients& c = which == 0 ? t.before_coefficients : t.after_coefficients;
        const std::string colour = which == 0 ? "#c0392b" : kCalColour;
        if (c.valid()) {
            std::vector<double> xy;
            for (int d = 0; d <= 360; d += 3) {
                const double v = std::clamp(c.evaluate(d), -ymax, ymax);
                xy.push_back(ax.px(d));
                xy.push_back(ax.py(v));
            }
            svg.polyline(xy, "fill:none;stroke-width:1;stroke-dasharray:4 3;stroke:" + colour);
        }
        std::vector<double> xy;
        for (int i = 0; i < kDeviationBins; ++i) {
            const double v = bins[size_t(i)];
            if (!std::isfinite(v)) continue;
            xy.push_back(ax.px(t.heading_deg[size_t(i)]));
            xy.push_back(ax.py(std::clamp(v, -ymax, ymax)));
        }
        svg.polyline(xy, "fill:none;stroke-width:1.5;stroke:" + colour);
        svg.dots(xy, 3, colour);
    }
    svg.text(left, top + h + 50, "red: before calibration; green: after; dashed: Smith's A + B sinψ + C cosψ + D sin2ψ + E cos2ψ",
             "start", 12);
    Figure f;
    f.name = "deviation";
    f.title = "Compass deviation against heading";
    f.caption = "Compass heading minus the reference heading, the mean of every 15° bin (the table below). " + note;
    f.svg = svg.finish(f.title);
    return f;
}

}  // namespace

NormStats norm_error_stats(std::span<const Vec3> vectors, double field_norm_uT) {
    NormStats s;
    double sum = 0, sum2 = 0;
    s.min = std::numeric_limits<double>::infinity();
    s.max = -s.min;
    for (const Vec3& v : vectors) {
        const double e = v.norm() - field_norm_uT;
        if (!std::isfinite(e)) continue;
        sum += e;
        sum2 += e * e;
        s.min = std::min(s.min, e);
        s.max = std::max(s.max, e);
        ++s.n;
    }
    if (s.n == 0) return NormStats{};
    s.mean = sum / double(s.n);
    s.rms = std::sqrt(sum2 / double(s.n));
    return s;
}

double equal_area_coverage(std::span<const Vec3> vectors, int lon_cells, int lat_cells) {
    if (lon_cells < 1 || lat_cells < 1) return 0.0;
    std::vector<char> hit(std::size_t(lon_cells) * std::size_t(lat_cells), 0);
    for (const Vec3& h : vectors) {
        const double n = h.norm();
        if (!(n > 0) || !std::isfinite(n)) continue;
        const double az = std::atan2(h.y(), h.x());
        const double sl = std::clamp(h.z() / n, -1.0, 1.0);
        const int i = std::clamp(int((az + std::numbers::pi) / (2 * std::numbers::pi) * lon_cells), 0, lon_cells - 1);
        const int j = std::clamp(int((sl + 1) / 2 * lat_cells), 0, lat_cells - 1);
        hit[std::size_t(j) * std::size_t(lon_cells) + std::size_t(i)] = 1;
    }
    return double(std::count(hit.begin(), hit.end(), 1)) / double(hit.size());
}

double level_heading_deg(const Vec3& h) {
    return wrap_360(std::atan2(-h.y(), h.x()) * 180.0 / std::numbers::pi);
}

double angle_diff_deg(double a, double b) { return wrap_180(a - b); }

HeadingTrace heading_trace(std::span<const double> t_s, std::span<const Vec3> raw_uT, const Calibration& calibration,
                           std::span<const double> reference_deg, double declination_deg) {
    HeadingTrace tr;
    const std::size_t n = std::min({t_s.size(), raw_uT.size(), reference_deg.size()});
    for (std::size_t k = 0; k < n; ++k) {
        tr.t_s.push_back(t_s[k]);
        tr.error_before_deg.push_back(angle_diff_deg(level_heading_deg(raw_uT[k]) + declination_deg, reference_deg[k]));
        tr.error_after_deg.push_back(
            angle_diff_deg(level_heading_deg(calibration.apply(raw_uT[k])) + declination_deg, reference_deg[k]));
    }
    tr.note = "Level heading atan2(−y, x) of the sensor frame taken as the platform frame (x forward, y right, z down)" +
              std::string(declination_deg != 0.0 ? ", plus declination " + fmt(declination_deg, 2) + "°." : ".") +
              " A constant offset after calibration is the small frame rotation a symmetric calibration cannot see"
              " (als.md §4.3), which the inter-sensor alignment removes.";
    return tr;
}

std::vector<Figure> make_figures(const SensorReport& sensor, std::size_t max_points) {
    std::vector<Figure> out;
    out.push_back(projections(sensor, max_points));
    out.push_back(norm_error(sensor));
    out.push_back(coverage(sensor, max_points));
    if (sensor.heading && !sensor.heading->t_s.empty()) out.push_back(heading(*sensor.heading, max_points));
    if (sensor.deviation) out.push_back(deviation(*sensor.deviation, sensor.deviation_note));
    return out;
}

}  // namespace magcal::report
