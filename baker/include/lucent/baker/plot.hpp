// lucent baker: line charts for `lucent study`, drawn without a plotting
// library (the baker writes PNG through render.hpp's write_image).
//
// A Chart is a set of series over logarithmic or linear axes. draw_chart()
// rasterizes it into an Image: anti-aliased lines, square markers, dashed
// lines, labelled horizontal reference lines (a baseline such as translucent
// shadow maps), ringed highlighted points (the paper's configuration),
// decade ticks with labels, and a legend. Text is a built-in 5x7 bitmap font
// (printable ASCII). The output depends only on the chart (and the C
// library's log10, pow, sin and cos, which may differ by an ulp between
// platforms).
#pragma once

#include "lucent/baker/render.hpp"  // Image

#include <array>
#include <string>
#include <vector>

namespace lucent {

using Rgb = std::array<float, 3>;

struct ChartPoint {
    double x = 0.0, y = 0.0;
};

struct ChartSeries {
    std::string name;  // legend text
    Rgb colour{0.0f, 0.0f, 0.0f};
    bool dashed = false;
    std::vector<ChartPoint> points;  // drawn in this order; non-finite or, on a log axis, non-positive points are skipped
};

struct ChartLine {  // a horizontal reference line across the plot
    std::string name;
    double y = 0.0;
    Rgb colour{0.4f, 0.4f, 0.4f};
};

struct ChartMark {  // a ringed point with a label beside it
    std::string label;
    ChartPoint at;
};

struct Chart {
    std::string title, x_label, y_label;
    bool log_x = true, log_y = true;
    std::vector<ChartSeries> series;
    std::vector<ChartLine> lines;
    std::vector<ChartMark> marks;
    uint32_t width = 1200, height = 720;  // pixels, 320..8192 each
};

// Throws Error(Status::usage) for a size outside 320..8192. A chart with no
// drawable point gives axes over [1, 10] and the legend.
Image draw_chart(const Chart& chart);

// Pixel position of a data point in draw_chart's image of `chart` (for tests
// and for annotating): x right, y down; false when the point is not drawable.
bool chart_pixel(const Chart& chart, ChartPoint p, double& px, double& py);

}  // namespace lucent
