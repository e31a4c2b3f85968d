// Small SVG writers for the reports: line plots against time, and orthographic views of a
// scene (top: x–y, side: x–z) with polygons, circles, round-capped segments and polylines.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

namespace nullspace::apps {

struct Series {
  std::string label;
  std::vector<double> x, y;
  std::string color;  // empty: from the palette
  bool dashed = false;
};

struct HorizontalLine {
  double y = 0.0;
  std::string label;
  std::string color = "#888888";
};

struct LinePlot {
  std::string title, x_label, y_label;
  std::vector<Series> series;
  std::vector<HorizontalLine> lines;
  std::optional<double> y_min, y_max;  // default: from the data
};

/// The plot as a standalone SVG document.
std::string render_line_plot(const LinePlot& plot, int width = 760, int height = 360);

/// Grouped bars with error bars: one group per category (a family), one bar per series (a
/// method) in each, value and interval in [y_min, y_max].
struct BarChart {
  std::string title, y_label;
  std::vector<std::string> categories;
  struct BarSeries {
    std::string label;
    std::vector<double> value, low, high;  // one per category; NaN: no bar
  };
  std::vector<BarSeries> series;
  double y_min = 0.0, y_max = 1.0;
};

/// The chart as a standalone SVG document (bars of class "bar", error bars of class "error-bar").
std::string render_bar_chart(const BarChart& chart, int width = 860, int height = 380);

/// A 2-D drawing in metres; the view fits its content with equal axis scales. Elements are
/// drawn by increasing `layer` (within a layer: polygons, circles, strokes, markers), labels
/// last; a non-empty `css_class` becomes the element's class attribute.
struct Drawing {
  struct Polygon {
    std::vector<Eigen::Vector2d> points;
    std::string fill, stroke;
    double opacity = 1.0;  // of the fill
    int layer = 0;
    std::string css_class{};
    bool hatched = false;    // diagonal hatching in the stroke colour over the fill
    bool dashed = false;     // dashed outline
    double stroke_px = 1.0;  // outline width
  };
  struct Circle {
    Eigen::Vector2d centre;
    double radius;
    std::string fill, stroke;
    double opacity = 1.0;
    int layer = 0;
    std::string css_class{};
    bool hatched = false;
    bool dashed = false;
    double stroke_px = 1.0;
  };
  struct Stroke {  // a polyline of given width in metres (round caps and joins) or in pixels
    std::vector<Eigen::Vector2d> points;
    std::string color;
    double width_m = 0.0;   // > 0: in metres (a capsule seen from the side)
    double width_px = 1.5;  // used when width_m is 0
    bool dashed = false;
    double opacity = 1.0;
    int layer = 0;
    std::string css_class{};
  };
  enum class Symbol { Swatch, Hatched, Line, DashedLine, Cross, Diamond };
  /// A point event (a contact, a stop): a symbol of fixed size in pixels, with a tooltip.
  struct Marker {
    Eigen::Vector2d at;
    Symbol symbol = Symbol::Cross;  // Cross or Diamond
    std::string color;
    std::string title;  // the tooltip (<title>)
    int layer = 0;
    std::string css_class{};
    double size_px = 7.0;  // half the symbol's width
  };
  struct Label {
    Eigen::Vector2d at;
    std::string text;
  };
  struct LegendEntry {
    std::string color, text;
    Symbol symbol = Symbol::Swatch;
  };
  std::string title, x_label, y_label;
  std::vector<Polygon> polygons;
  std::vector<Circle> circles;
  std::vector<Stroke> strokes;
  std::vector<Marker> markers;
  std::vector<Label> labels;
  std::vector<LegendEntry> legend;
};

std::string render_drawing(const Drawing& drawing, int width = 560, int height = 480);

/// 2-D convex hull (Andrew's monotone chain), counter-clockwise.
std::vector<Eigen::Vector2d> convex_hull(std::vector<Eigen::Vector2d> points);

/// The project's colour palette, by index (wraps).
const char* palette(int i);

}  // namespace nullspace::apps
