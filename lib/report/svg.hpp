#pragma once
// A minimal SVG writer for the calibration report: shapes, text and plot axes, nothing else.
// Our own code (no plotting library): every figure is a self-contained <svg> with no external refs.
#include <string>
#include <string_view>
#include <vector>

namespace magcal::report {

std::string xml_escape(std::string_view text);
std::string fmt(double v, int decimals = 1);  // fixed-point, locale-independent
// About `count` round tick values covering [lo, hi].
std::vector<double> nice_ticks(double lo, double hi, int count = 5);

class Svg {
public:
    Svg(double width, double height);
    void rect(double x, double y, double w, double h, std::string_view style);
    void circle(double cx, double cy, double r, std::string_view style);
    void line(double x1, double y1, double x2, double y2, std::string_view style);
    // Points as x0,y0,x1,y1,... in pixels.
    void polyline(const std::vector<double>& xy, std::string_view style);
    void text(double x, double y, std::string_view text, std::string_view anchor = "start", double size = 12,
              std::string_view extra_style = "");
    void raw(std::string_view markup) { body_ += markup; }
    // Many small dots as one <path> (keeps files small for thousands of samples).
    void dots(const std::vector<double>& xy, double r, std::string_view fill);
    // Content between these is clipped to the box (a nested <svg> viewport keeping the same coordinates,
    // so no element ids are needed: many figures can share one HTML page).
    void begin_clip(double x, double y, double w, double h);
    void end_clip() { body_ += "</svg>\n"; }
    std::string finish(std::string_view title) const;
    double width() const { return w_; }
    double height() const { return h_; }

private:
    double w_, h_;
    std::string body_;
};

// A data rectangle mapped onto a pixel box, with ticks, grid and labels.
struct Axes {
    double left, top, width, height;          // pixel box
    double xmin = 0, xmax = 1, ymin = 0, ymax = 1;
    double px(double x) const { return left + (x - xmin) / (xmax - xmin) * width; }
    double py(double y) const { return top + height - (y - ymin) / (ymax - ymin) * height; }
    bool inside(double x, double y) const { return x >= xmin && x <= xmax && y >= ymin && y <= ymax; }
    void draw(Svg& svg, std::string_view xlabel, std::string_view ylabel, std::string_view title = "") const;
};

}  // namespace magcal::report
