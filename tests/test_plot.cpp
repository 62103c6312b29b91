// The study's charts (plot.hpp): data lands where the axes say, in the
// series' colour; dashes leave gaps; bad points and bad sizes are handled.
#include "lucent/baker/error.hpp"
#include "lucent/baker/plot.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <limits>

using namespace lucent;

namespace {

Rgb pixel(const Image& image, double x, double y) {
    const size_t i = (size_t(y) * image.width + size_t(x)) * 3;
    return {image.rgb[i], image.rgb[i + 1], image.rgb[i + 2]};
}

bool near_colour(const Rgb& a, const Rgb& b, float tolerance = 0.02f) {
    for (size_t k = 0; k < 3; ++k)
        if (std::fabs(a[k] - b[k]) > tolerance) return false;
    return true;
}

Chart two_point_chart(bool dashed) {
    Chart chart;
    chart.title = "test";
    ChartSeries s;
    s.name = "series";
    s.colour = {0.9f, 0.1f, 0.2f};
    s.dashed = dashed;
    s.points = {{1e3, 0.01}, {1e6, 0.1}};
    chart.series.push_back(s);
    return chart;
}

}  // namespace

TEST_CASE("A chart puts each point where its log axes say and draws it in the series colour", "[plot]") {
    const Chart chart = two_point_chart(false);
    const Image image = draw_chart(chart);
    REQUIRE(image.width == chart.width);
    REQUIRE(image.rgb.size() == size_t(chart.width) * chart.height * 3);
    double ax, ay, bx, by, mx, my;
    REQUIRE(chart_pixel(chart, {1e3, 0.01}, ax, ay));
    REQUIRE(chart_pixel(chart, {1e6, 0.1}, bx, by));
    // The geometric midpoint of the data is the pixel midpoint on log axes.
    REQUIRE(chart_pixel(chart, {std::sqrt(1e3 * 1e6), std::sqrt(0.01 * 0.1)}, mx, my));
    CHECK(mx == Approx((ax + bx) / 2));
    CHECK(my == Approx((ay + by) / 2));
    CHECK(bx > ax);  // x grows to the right
    CHECK(by < ay);  // y grows upwards
    for (double x : {ax, bx, mx}) CHECK(x > 0.0);
    CHECK(near_colour(pixel(image, ax, ay), chart.series[0].colour));  // marker
    CHECK(near_colour(pixel(image, bx, by), chart.series[0].colour));
    CHECK(near_colour(pixel(image, mx, my), chart.series[0].colour, 0.25f));  // the line between (anti-aliased)
    // Off the line, inside the plot: background or grid, never the series.
    CHECK(!near_colour(pixel(image, mx, my - 40), chart.series[0].colour, 0.3f));
    // Drawing is deterministic.
    CHECK(draw_chart(chart).rgb == image.rgb);
}

TEST_CASE("A dashed series leaves gaps along its line and a solid one does not", "[plot]") {
    for (bool dashed : {false, true}) {
        const Chart chart = two_point_chart(dashed);
        const Image image = draw_chart(chart);
        double ax, ay, bx, by;
        REQUIRE(chart_pixel(chart, chart.series[0].points[0], ax, ay));
        REQUIRE(chart_pixel(chart, chart.series[0].points[1], bx, by));
        int on = 0, off = 0;
        for (int k = 10; k < 190; ++k) {  // sample between the markers
            const double t = k / 200.0;
            if (near_colour(pixel(image, ax + t * (bx - ax), ay + t * (by - ay)), chart.series[0].colour, 0.25f))
                ++on;
            else
                ++off;
        }
        if (dashed) {
            CHECK(on > 60);
            CHECK(off > 30);
        } else {
            CHECK(off == 0);
        }
    }
}

TEST_CASE("Reference lines, marks and the legend are drawn, and undrawable points are skipped", "[plot]") {
    Chart chart = two_point_chart(false);
    const double inf = std::numeric_limits<double>::infinity(), nan = std::numeric_limits<double>::quiet_NaN();
    chart.series[0].points.insert(chart.series[0].points.begin() + 1, {{-5.0, 0.05}, {1e4, 0.0}, {inf, 0.05}, {1e4, nan}});
    chart.lines.push_back({"baseline", 0.03, {0.1f, 0.6f, 0.3f}});
    chart.marks.push_back({"here", {1e6, 0.1}});
    double px, py;
    CHECK(!chart_pixel(chart, {-5.0, 0.05}, px, py));  // not on a log axis
    CHECK(!chart_pixel(chart, {1e4, 0.0}, px, py));
    CHECK(!chart_pixel(chart, {inf, 0.05}, px, py));
    const Image image = draw_chart(chart);
    REQUIRE(chart_pixel(chart, {3e4, 0.03}, px, py));
    bool line_found = false;  // dashes: some pixel on the row near px
    for (int dx = -8; dx <= 8 && !line_found; ++dx) line_found = near_colour(pixel(image, px + dx, py), chart.lines[0].colour, 0.1f);
    CHECK(line_found);
    // The undrawable points broke the polyline into two markers: no line
    // between them, so the old midpoint is background.
    double ax, ay, bx, by;
    REQUIRE(chart_pixel(chart, {1e3, 0.01}, ax, ay));
    REQUIRE(chart_pixel(chart, {1e6, 0.1}, bx, by));
    CHECK(!near_colour(pixel(image, (ax + bx) / 2, (ay + by) / 2), chart.series[0].colour, 0.3f));
    // Legend swatch right of the plot in the series colour.
    bool swatch = false;
    for (uint32_t y = 0; y < 120 && !swatch; ++y)
        for (uint32_t x = uint32_t(bx) + 20; x < image.width && !swatch; ++x) swatch = near_colour(pixel(image, x, y), chart.series[0].colour);
    CHECK(swatch);
    // Linear axes accept zero and negative values.
    chart.log_x = chart.log_y = false;
    CHECK(chart_pixel(chart, {-5.0, 0.0}, px, py));
    CHECK_NOTHROW(draw_chart(chart));
}

TEST_CASE("A chart without data draws its frame, and sizes outside the limits are refused", "[plot]") {
    Chart empty;
    empty.series.push_back({"nothing", {0, 0, 0}, false, {}});
    const Image image = draw_chart(empty);
    CHECK(image.width == empty.width);
    empty.width = 100;
    CHECK_THROWS_AS(draw_chart(empty), Error);
    empty.width = 1200;
    empty.height = 9000;
    CHECK_THROWS_AS(draw_chart(empty), Error);
}
