// Line charts rasterized into an Image (plot.hpp).
#include "lucent/baker/plot.hpp"

#include "lucent/baker/error.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace lucent {
namespace {

// The classic 5x7 character-LCD font, printable ASCII 32..126, five columns
// per glyph with bit 0 at the top. Characters outside the range draw as '?'.
constexpr uint8_t font5x7[95][5] = {
    {0x00, 0x00, 0x00, 0x00, 0x00}, {0x00, 0x00, 0x5F, 0x00, 0x00}, {0x00, 0x07, 0x00, 0x07, 0x00}, {0x14, 0x7F, 0x14, 0x7F, 0x14},
    {0x24, 0x2A, 0x7F, 0x2A, 0x12}, {0x23, 0x13, 0x08, 0x64, 0x62}, {0x36, 0x49, 0x55, 0x22, 0x50}, {0x00, 0x05, 0x03, 0x00, 0x00},
    {0x00, 0x1C, 0x22, 0x41, 0x00}, {0x00, 0x41, 0x22, 0x1C, 0x00}, {0x14, 0x08, 0x3E, 0x08, 0x14}, {0x08, 0x08, 0x3E, 0x08, 0x08},
    {0x00, 0x50, 0x30, 0x00, 0x00}, {0x08, 0x08, 0x08, 0x08, 0x08}, {0x00, 0x60, 0x60, 0x00, 0x00}, {0x20, 0x10, 0x08, 0x04, 0x02},
    {0x3E, 0x51, 0x49, 0x45, 0x3E}, {0x00, 0x42, 0x7F, 0x40, 0x00}, {0x42, 0x61, 0x51, 0x49, 0x46}, {0x21, 0x41, 0x45, 0x4B, 0x31},
    {0x18, 0x14, 0x12, 0x7F, 0x10}, {0x27, 0x45, 0x45, 0x45, 0x39}, {0x3C, 0x4A, 0x49, 0x49, 0x30}, {0x01, 0x71, 0x09, 0x05, 0x03},
    {0x36, 0x49, 0x49, 0x49, 0x36}, {0x06, 0x49, 0x49, 0x29, 0x1E}, {0x00, 0x36, 0x36, 0x00, 0x00}, {0x00, 0x56, 0x36, 0x00, 0x00},
    {0x08, 0x14, 0x22, 0x41, 0x00}, {0x14, 0x14, 0x14, 0x14, 0x14}, {0x00, 0x41, 0x22, 0x14, 0x08}, {0x02, 0x01, 0x51, 0x09, 0x06},
    {0x32, 0x49, 0x79, 0x41, 0x3E}, {0x7E, 0x11, 0x11, 0x11, 0x7E}, {0x7F, 0x49, 0x49, 0x49, 0x36}, {0x3E, 0x41, 0x41, 0x41, 0x22},
    {0x7F, 0x41, 0x41, 0x22, 0x1C}, {0x7F, 0x49, 0x49, 0x49, 0x41}, {0x7F, 0x09, 0x09, 0x09, 0x01}, {0x3E, 0x41, 0x49, 0x49, 0x7A},
    {0x7F, 0x08, 0x08, 0x08, 0x7F}, {0x00, 0x41, 0x7F, 0x41, 0x00}, {0x20, 0x40, 0x41, 0x3F, 0x01}, {0x7F, 0x08, 0x14, 0x22, 0x41},
    {0x7F, 0x40, 0x40, 0x40, 0x40}, {0x7F, 0x02, 0x0C, 0x02, 0x7F}, {0x7F, 0x04, 0x08, 0x10, 0x7F}, {0x3E, 0x41, 0x41, 0x41, 0x3E},
    {0x7F, 0x09, 0x09, 0x09, 0x06}, {0x3E, 0x41, 0x51, 0x21, 0x5E}, {0x7F, 0x09, 0x19, 0x29, 0x46}, {0x46, 0x49, 0x49, 0x49, 0x31},
    {0x01, 0x01, 0x7F, 0x01, 0x01}, {0x3F, 0x40, 0x40, 0x40, 0x3F}, {0x1F, 0x20, 0x40, 0x20, 0x1F}, {0x3F, 0x40, 0x38, 0x40, 0x3F},
    {0x63, 0x14, 0x08, 0x14, 0x63}, {0x07, 0x08, 0x70, 0x08, 0x07}, {0x61, 0x51, 0x49, 0x45, 0x43}, {0x00, 0x7F, 0x41, 0x41, 0x00},
    {0x02, 0x04, 0x08, 0x10, 0x20}, {0x00, 0x41, 0x41, 0x7F, 0x00}, {0x04, 0x02, 0x01, 0x02, 0x04}, {0x40, 0x40, 0x40, 0x40, 0x40},
    {0x00, 0x01, 0x02, 0x04, 0x00}, {0x20, 0x54, 0x54, 0x54, 0x78}, {0x7F, 0x48, 0x44, 0x44, 0x38}, {0x38, 0x44, 0x44, 0x44, 0x20},
    {0x38, 0x44, 0x44, 0x48, 0x7F}, {0x38, 0x54, 0x54, 0x54, 0x18}, {0x08, 0x7E, 0x09, 0x01, 0x02}, {0x0C, 0x52, 0x52, 0x52, 0x3E},
    {0x7F, 0x08, 0x04, 0x04, 0x78}, {0x00, 0x44, 0x7D, 0x40, 0x00}, {0x20, 0x40, 0x44, 0x3D, 0x00}, {0x7F, 0x10, 0x28, 0x44, 0x00},
    {0x00, 0x41, 0x7F, 0x40, 0x00}, {0x7C, 0x04, 0x18, 0x04, 0x78}, {0x7C, 0x08, 0x04, 0x04, 0x78}, {0x38, 0x44, 0x44, 0x44, 0x38},
    {0x7C, 0x14, 0x14, 0x14, 0x08}, {0x08, 0x14, 0x14, 0x18, 0x7C}, {0x7C, 0x08, 0x04, 0x04, 0x08}, {0x48, 0x54, 0x54, 0x54, 0x20},
    {0x04, 0x3F, 0x44, 0x40, 0x20}, {0x3C, 0x40, 0x40, 0x20, 0x7C}, {0x1C, 0x20, 0x40, 0x20, 0x1C}, {0x3C, 0x40, 0x30, 0x40, 0x3C},
    {0x44, 0x28, 0x10, 0x28, 0x44}, {0x0C, 0x50, 0x50, 0x50, 0x3C}, {0x44, 0x64, 0x54, 0x4C, 0x44}, {0x00, 0x08, 0x36, 0x41, 0x00},
    {0x00, 0x00, 0x7F, 0x00, 0x00}, {0x00, 0x41, 0x36, 0x08, 0x00}, {0x08, 0x04, 0x08, 0x10, 0x08},
};

constexpr int glyph_scale = 2;                  // font pixels -> image pixels
constexpr int glyph_advance = 6 * glyph_scale;  // 5 columns and a gap
constexpr int glyph_height = 7 * glyph_scale;

double text_width(const std::string& s) { return double(s.size()) * glyph_advance - glyph_scale; }

// The plot area inside the image, and the (transformed) data range it shows.
struct Frame {
    double left = 0, top = 0, right = 0, bottom = 0;
    double x0 = 0, x1 = 1, y0 = 0, y1 = 1;  // log10 on log axes
    bool log_x = true, log_y = true;
};

bool transform(bool log_axis, double v, double& out) {
    if (!std::isfinite(v) || (log_axis && v <= 0.0)) return false;
    out = log_axis ? std::log10(v) : v;
    return true;
}

// Pads a range by 6% on both sides; an empty or single-value range becomes
// one unit (a decade on log axes) around its value.
void pad_range(double& lo, double& hi, bool log_axis) {
    if (!(lo <= hi)) {
        lo = 0.0;
        hi = 1.0;
        return;
    }
    if (hi - lo < 1e-9 * std::max(1.0, std::fabs(hi))) {
        lo -= 0.5;
        hi += 0.5;
        return;
    }
    const double pad = 0.06 * (hi - lo);
    lo -= pad;
    hi += pad;
    if (!log_axis && lo < 0.0 && lo + pad >= 0.0) lo = 0.0;  // data starting at zero keeps its zero line at the edge
}

Frame chart_frame(const Chart& chart) {
    Frame f;
    f.log_x = chart.log_x;
    f.log_y = chart.log_y;
    f.left = 100;
    f.top = 44;
    double legend = 0.0;  // the widest legend entry
    for (const ChartSeries& s : chart.series) legend = std::max(legend, text_width(s.name));
    for (const ChartLine& l : chart.lines) legend = std::max(legend, text_width(l.name));
    f.right = std::max(f.left + 100.0, double(chart.width) - 76 - legend);
    f.bottom = double(chart.height) - 64;
    double xlo = std::numeric_limits<double>::infinity(), xhi = -xlo, ylo = xlo, yhi = -xlo;
    auto take = [&](ChartPoint p) {
        double x, y;
        if (!transform(f.log_x, p.x, x) || !transform(f.log_y, p.y, y)) return;
        xlo = std::min(xlo, x);
        xhi = std::max(xhi, x);
        ylo = std::min(ylo, y);
        yhi = std::max(yhi, y);
    };
    for (const ChartSeries& s : chart.series)
        for (ChartPoint p : s.points) take(p);
    for (const ChartMark& m : chart.marks) take(m.at);
    for (const ChartLine& l : chart.lines) {
        double y;
        if (!transform(f.log_y, l.y, y)) continue;
        ylo = std::min(ylo, y);
        yhi = std::max(yhi, y);
    }
    // A range too wide for binary64 (values near 1e308 on a linear axis) is
    // drawn as an empty one rather than producing infinite pixel positions.
    if (!std::isfinite(xhi - xlo)) xlo = 1.0, xhi = 0.0;
    if (!std::isfinite(yhi - ylo)) ylo = 1.0, yhi = 0.0;
    pad_range(xlo, xhi, f.log_x);
    pad_range(ylo, yhi, f.log_y);
    f.x0 = xlo;
    f.x1 = xhi;
    f.y0 = ylo;
    f.y1 = yhi;
    return f;
}

double to_px(const Frame& f, double x) { return f.left + (x - f.x0) / (f.x1 - f.x0) * (f.right - f.left); }
double to_py(const Frame& f, double y) { return f.bottom - (y - f.y0) / (f.y1 - f.y0) * (f.bottom - f.top); }

struct Canvas {
    Image image;
    struct Rect2 {
        double x0, y0, x1, y1;
    };

    void blend(int x, int y, const Rgb& c, double alpha) {
        if (x < 0 || y < 0 || x >= int(image.width) || y >= int(image.height) || alpha <= 0.0) return;
        float* p = &image.rgb[(size_t(y) * image.width + size_t(x)) * 3];
        const float a = float(std::min(alpha, 1.0));
        for (size_t k = 0; k < 3; ++k) p[k] = p[k] * (1.0f - a) + c[k] * a;
    }

    void fill(double x0, double y0, double x1, double y1, const Rgb& c) {
        if (!std::isfinite(x0) || !std::isfinite(y0) || !std::isfinite(x1) || !std::isfinite(y1)) return;
        for (int y = int(std::floor(y0)); y < int(std::ceil(y1)); ++y)
            for (int x = int(std::floor(x0)); x < int(std::ceil(x1)); ++x) blend(x, y, c, 1.0);
    }

    // A segment of the given width, coverage from the pixel centre's distance
    // to it (a one-pixel ramp), restricted to [cx0, cx1] x [cy0, cy1].
    void segment(double ax, double ay, double bx, double by, double width, const Rgb& c, const Rect2& box) {
        if (!std::isfinite(ax) || !std::isfinite(ay) || !std::isfinite(bx) || !std::isfinite(by)) return;
        const double r = width * 0.5 + 0.5;
        const int x0 = int(std::floor(std::max(std::min(ax, bx) - r, box.x0)));
        const int x1 = int(std::ceil(std::min(std::max(ax, bx) + r, box.x1)));
        const int y0 = int(std::floor(std::max(std::min(ay, by) - r, box.y0)));
        const int y1 = int(std::ceil(std::min(std::max(ay, by) + r, box.y1)));
        const double dx = bx - ax, dy = by - ay, len2 = dx * dx + dy * dy;
        for (int y = y0; y <= y1; ++y)
            for (int x = x0; x <= x1; ++x) {
                const double px = x + 0.5, py = y + 0.5;
                double t = len2 > 0.0 ? ((px - ax) * dx + (py - ay) * dy) / len2 : 0.0;
                t = std::clamp(t, 0.0, 1.0);
                const double ex = px - (ax + t * dx), ey = py - (ay + t * dy);
                blend(x, y, c, r - std::sqrt(ex * ex + ey * ey));
            }
    }

    void text(double x, double y, const std::string& s, const Rgb& c, bool vertical = false) {
        int pen = 0;
        for (unsigned char ch : s) {
            const int g = ch >= 32 && ch <= 126 ? ch - 32 : '?' - 32;
            for (int col = 0; col < 5; ++col)
                for (int row = 0; row < 7; ++row) {
                    if (!((font5x7[g][col] >> row) & 1)) continue;
                    for (int sy = 0; sy < glyph_scale; ++sy)
                        for (int sx = 0; sx < glyph_scale; ++sx) {
                            const int u = pen + col * glyph_scale + sx, v = row * glyph_scale + sy;
                            if (vertical)  // reads bottom to top
                                blend(int(x) + v, int(y) - u, c, 1.0);
                            else
                                blend(int(x) + u, int(y) + v, c, 1.0);
                        }
                }
            pen += glyph_advance;
        }
    }
};

// Tick label: 3 significant digits at most, k/M/G above a thousand.
std::string tick_label(double v) {
    char buf[32];
    const double a = std::fabs(v);
    if (a >= 1e9) std::snprintf(buf, sizeof buf, "%gG", v / 1e9);
    else if (a >= 1e6) std::snprintf(buf, sizeof buf, "%gM", v / 1e6);
    else if (a >= 1e4) std::snprintf(buf, sizeof buf, "%gk", v / 1e3);
    else std::snprintf(buf, sizeof buf, "%.3g", v);
    return buf;
}

// Tick values inside [lo, hi] (transformed): on a log axis 1, 2, 5 per
// decade, thinned to 1 per decade when the range spans more than 3 decades;
// on a linear axis a 1/2/5 step giving 4 to 10 ticks.
std::vector<double> ticks(double lo, double hi, bool log_axis) {
    std::vector<double> out;
    if (log_axis) {
        const bool thin = hi - lo > 3.0;
        for (int d = int(std::floor(lo)); d <= int(std::ceil(hi)); ++d)
            for (double m : {1.0, 2.0, 5.0}) {
                if (thin && m != 1.0) continue;
                const double v = std::log10(m) + d;
                if (v >= lo && v <= hi) out.push_back(v);
            }
        return out;
    }
    const double raw = (hi - lo) / 6.0;
    const double mag = std::pow(10.0, std::floor(std::log10(raw)));
    double step = mag;
    for (double m : {1.0, 2.0, 5.0, 10.0})
        if (mag * m >= raw) {
            step = mag * m;
            break;
        }
    for (double v = std::ceil(lo / step) * step; v <= hi + 1e-12 * step; v += step) out.push_back(std::fabs(v) < 1e-12 * step ? 0.0 : v);
    return out;
}

}  // namespace

bool chart_pixel(const Chart& chart, ChartPoint p, double& px, double& py) {
    const Frame f = chart_frame(chart);
    double x, y;
    if (!transform(f.log_x, p.x, x) || !transform(f.log_y, p.y, y)) return false;
    px = to_px(f, x);
    py = to_py(f, y);
    return true;
}

Image draw_chart(const Chart& chart) {
    if (chart.width < 320 || chart.width > 8192 || chart.height < 320 || chart.height > 8192)
        throw Error(Status::usage, "chart size must be 320..8192 pixels per side");
    const Frame f = chart_frame(chart);
    Canvas cv;
    cv.image.width = chart.width;
    cv.image.height = chart.height;
    cv.image.rgb.assign(size_t(chart.width) * chart.height * 3, 1.0f);
    const Rgb black{0.0f, 0.0f, 0.0f}, grid{0.88f, 0.88f, 0.88f}, ink{0.25f, 0.25f, 0.25f};
    const Canvas::Rect2 whole{0.0, 0.0, double(chart.width), double(chart.height)};
    const Canvas::Rect2 area{f.left, f.top, f.right, f.bottom};

    // Grid and tick labels.
    for (double t : ticks(f.x0, f.x1, f.log_x)) {
        const double x = to_px(f, t);
        cv.segment(x, f.top, x, f.bottom, 1.0, grid, whole);
        const std::string label = tick_label(f.log_x ? std::pow(10.0, t) : t);
        cv.text(x - text_width(label) / 2, f.bottom + 8, label, ink);
    }
    for (double t : ticks(f.y0, f.y1, f.log_y)) {
        const double y = to_py(f, t);
        cv.segment(f.left, y, f.right, y, 1.0, grid, whole);
        const std::string label = tick_label(f.log_y ? std::pow(10.0, t) : t);
        cv.text(f.left - 8 - text_width(label), y - glyph_height / 2.0, label, ink);
    }
    cv.segment(f.left, f.bottom, f.right, f.bottom, 1.5, black, whole);
    cv.segment(f.left, f.top, f.left, f.bottom, 1.5, black, whole);
    cv.text((f.left + f.right - text_width(chart.title)) / 2, 14, chart.title, black);
    cv.text((f.left + f.right - text_width(chart.x_label)) / 2, f.bottom + 34, chart.x_label, black);
    cv.text(14, (f.top + f.bottom + text_width(chart.y_label)) / 2, chart.y_label, black, true);

    // Reference lines, dashed, labelled at their right end.
    for (const ChartLine& l : chart.lines) {
        double y;
        if (!transform(f.log_y, l.y, y)) continue;
        const double py = to_py(f, y);
        for (double x = f.left; x < f.right; x += 14) cv.segment(x, py, std::min(x + 8, f.right), py, 1.5, l.colour, area);
        cv.text(f.right - text_width(l.name) - 4, py - glyph_height - 3, l.name, l.colour);
    }

    // Series: polyline (dashed by arc length), then square markers.
    for (const ChartSeries& s : chart.series) {
        bool have = false;
        double qx = 0, qy = 0, run = 0;
        for (ChartPoint p : s.points) {
            double x, y;
            if (!transform(f.log_x, p.x, x) || !transform(f.log_y, p.y, y)) {
                have = false;
                continue;
            }
            const double px = to_px(f, x), py = to_py(f, y);
            if (have) {
                if (!s.dashed) {
                    cv.segment(qx, qy, px, py, 2.0, s.colour, area);
                } else {
                    const double len = std::hypot(px - qx, py - qy);
                    for (double a = 0; a < len;) {
                        const double phase = std::fmod(run, 14.0), step = std::min(len - a, phase < 8.0 ? 8.0 - phase : 14.0 - phase);
                        if (phase < 8.0 && len > 0)
                            cv.segment(qx + (px - qx) * a / len, qy + (py - qy) * a / len, qx + (px - qx) * (a + step) / len,
                                       qy + (py - qy) * (a + step) / len, 2.0, s.colour, area);
                        a += step;
                        run += step;
                    }
                }
            }
            qx = px;
            qy = py;
            have = true;
        }
        for (ChartPoint p : s.points) {
            double x, y;
            if (!transform(f.log_x, p.x, x) || !transform(f.log_y, p.y, y)) continue;
            const double px = to_px(f, x), py = to_py(f, y);
            cv.fill(px - 3, py - 3, px + 3, py + 3, s.colour);
        }
    }

    // Marks: a ring and a label.
    for (const ChartMark& m : chart.marks) {
        double x, y;
        if (!transform(f.log_x, m.at.x, x) || !transform(f.log_y, m.at.y, y)) continue;
        const double px = to_px(f, x), py = to_py(f, y);
        for (int k = 0; k < 48; ++k) {
            const double a0 = k * 2.0 * M_PI / 48, a1 = (k + 1) * 2.0 * M_PI / 48;
            cv.segment(px + 9 * std::cos(a0), py + 9 * std::sin(a0), px + 9 * std::cos(a1), py + 9 * std::sin(a1), 2.0, black, whole);
        }
        cv.text(px + 13, py - glyph_height - 2, m.label, black);
    }

    // Legend, right of the plot.
    double ly = f.top;
    const double lx = f.right + 20;
    for (const ChartSeries& s : chart.series) {
        if (s.dashed)
            for (double x = lx; x < lx + 28; x += 14) cv.segment(x, ly + 7, x + 8, ly + 7, 2.0, s.colour, whole);
        else
            cv.segment(lx, ly + 7, lx + 28, ly + 7, 2.0, s.colour, whole);
        cv.fill(lx + 11, ly + 4, lx + 17, ly + 10, s.colour);
        cv.text(lx + 36, ly, s.name, black);
        ly += glyph_height + 10;
    }
    for (const ChartLine& l : chart.lines) {
        for (double x = lx; x < lx + 28; x += 14) cv.segment(x, ly + 7, x + 8, ly + 7, 1.5, l.colour, whole);
        cv.text(lx + 36, ly, l.name, black);
        ly += glyph_height + 10;
    }
    return std::move(cv.image);
}

}  // namespace lucent
