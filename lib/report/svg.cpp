#include "report/svg.hpp"

#include <cmath>
#include <cstdio>

namespace magcal::report {

std::string xml_escape(std::string_view text) {
    std::string out;
    out.reserve(text.size());
    for (char c : text) {
        switch (c) {
            case '&': out += "&amp;"; break;
            case '<': out += "&lt;"; break;
            case '>': out += "&gt;"; break;
            case '"': out += "&quot;"; break;
            case '\'': out += "&#39;"; break;
            default:
                // Control bytes are not allowed in XML 1.0; keep UTF-8 (high bytes) as it is.
                if (static_cast<unsigned char>(c) >= 0x20 || c == '\n' || c == '\t') out += c;
        }
    }
    return out;
}

std::string fmt(double v, int decimals) {
    if (!std::isfinite(v)) return "nan";
    char buf[48];
    std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
    std::string s = buf;
    if (s[0] == '-' && s.find_first_not_of("0.", 1) == std::string::npos) s.erase(0, 1);  // no "-0.0"
    return s;
}

std::vector<double> nice_ticks(double lo, double hi, int count) {
    std::vector<double> out;
    if (!(hi > lo) || !std::isfinite(lo) || !std::isfinite(hi) || count < 1) return out;
    const double raw = (hi - lo) / count;
    const double mag = std::pow(10.0, std::floor(std::log10(raw)));
    double step = mag;
    for (double m : {1.0, 2.0, 2.5, 5.0, 10.0})
        if (m * mag >= raw) {
            step = m * mag;
            break;
        }
    for (double t = std::ceil(lo / step) * step; t <= hi + 1e-9 * step && out.size() < 50; t += step)
        out.push_back(std::abs(t) < 1e-12 * step ? 0.0 : t);
    return out;
}

Svg::Svg(double width, double height) : w_(width), h_(height) {}

void Svg::rect(double x, double y, double w, double h, std::string_view style) {
    body_ += "<rect x=\"" + fmt(x) + "\" y=\"" + fmt(y) + "\" width=\"" + fmt(w) + "\" height=\"" + fmt(h) +
             "\" style=\"" + std::string(style) + "\"/>\n";
}

void Svg::circle(double cx, double cy, double r, std::string_view style) {
    body_ += "<circle cx=\"" + fmt(cx) + "\" cy=\"" + fmt(cy) + "\" r=\"" + fmt(r) + "\" style=\"" +
             std::string(style) + "\"/>\n";
}

void Svg::line(double x1, double y1, double x2, double y2, std::string_view style) {
    body_ += "<line x1=\"" + fmt(x1) + "\" y1=\"" + fmt(y1) + "\" x2=\"" + fmt(x2) + "\" y2=\"" + fmt(y2) +
             "\" style=\"" + std::string(style) + "\"/>\n";
}

void Svg::polyline(const std::vector<double>& xy, std::string_view style) {
    if (xy.size() < 4) return;
    body_ += "<polyline style=\"" + std::string(style) + "\" points=\"";
    for (std::size_t i = 0; i + 1 < xy.size(); i += 2) body_ += fmt(xy[i]) + "," + fmt(xy[i + 1]) + " ";
    body_ += "\"/>\n";
}

void Svg::text(double x, double y, std::string_view text, std::string_view anchor, double size,
               std::string_view extra_style) {
    body_ += "<text x=\"" + fmt(x) + "\" y=\"" + fmt(y) + "\" text-anchor=\"" + std::string(anchor) +
             "\" style=\"font:" + fmt(size) + "px sans-serif;" + std::string(extra_style) + "\">" + xml_escape(text) +
             "</text>\n";
}

void Svg::dots(const std::vector<double>& xy, double r, std::string_view fill) {
    if (xy.size() < 2) return;
    // Each dot is a zero-length segment with a round cap: one path element for all of them.
    body_ += "<path style=\"stroke:" + std::string(fill) + ";stroke-width:" + fmt(2 * r) +
             ";stroke-linecap:round;fill:none\" d=\"";
    for (std::size_t i = 0; i + 1 < xy.size(); i += 2) body_ += "M" + fmt(xy[i]) + " " + fmt(xy[i + 1]) + "h0";
    body_ += "\"/>\n";
}

void Svg::begin_clip(double x, double y, double w, double h) {
    body_ += "<svg x=\"" + fmt(x) + "\" y=\"" + fmt(y) + "\" width=\"" + fmt(w) + "\" height=\"" + fmt(h) + "\" viewBox=\"" +
             fmt(x) + " " + fmt(y) + " " + fmt(w) + " " + fmt(h) + "\" overflow=\"hidden\">\n";
}

std::string Svg::finish(std::string_view title) const {
    return "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + fmt(w_, 0) + "\" height=\"" + fmt(h_, 0) +
           "\" viewBox=\"0 0 " + fmt(w_, 0) + " " + fmt(h_, 0) + "\" role=\"img\">\n<title>" + xml_escape(title) +
           "</title>\n<rect width=\"100%\" height=\"100%\" style=\"fill:#fff\"/>\n" + body_ + "</svg>\n";
}

void Axes::draw(Svg& svg, std::string_view xlabel, std::string_view ylabel, std::string_view title) const {
    svg.rect(left, top, width, height, "fill:#fbfbfb;stroke:#888;stroke-width:1");
    const double xspan = xmax - xmin, yspan = ymax - ymin;
    const int xdec = xspan < 2 ? 2 : xspan < 20 ? 1 : 0;
    const int ydec = yspan < 2 ? 2 : yspan < 20 ? 1 : 0;
    for (double t : nice_ticks(xmin, xmax, 5)) {
        svg.line(px(t), top, px(t), top + height, "stroke:#e3e3e3;stroke-width:1");
        svg.text(px(t), top + height + 14, fmt(t, xdec), "middle", 10);
    }
    for (double t : nice_ticks(ymin, ymax, 5)) {
        svg.line(left, py(t), left + width, py(t), "stroke:#e3e3e3;stroke-width:1");
        svg.text(left - 4, py(t) + 3, fmt(t, ydec), "end", 10);
    }
    if (!xlabel.empty()) svg.text(left + width / 2, top + height + 30, xlabel, "middle", 11);
    if (!ylabel.empty())
        svg.raw("<text transform=\"translate(" + fmt(left - 38) + "," + fmt(top + height / 2) +
                ") rotate(-90)\" text-anchor=\"middle\" style=\"font:11px sans-serif\">" + xml_escape(ylabel) +
                "</text>\n");
    if (!title.empty()) svg.text(left + width / 2, top - 6, title, "middle", 12, "font-weight:bold");
}

}  // namespace magcal::report
