#include "apps/svg_plot.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>

#include "nullspace/models/srdf.hpp"  // xml_escape

namespace nullspace::apps {
namespace {

// "Nice" tick step for a range (1, 2 or 5 times a power of ten).
double tick_step(double range, int target) {
  if (!(range > 0.0)) return 1.0;
  const double raw = range / target;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  const double f = raw / mag;
  return (f < 1.5 ? 1.0 : f < 3.5 ? 2.0 : f < 7.5 ? 5.0 : 10.0) * mag;
}

std::string number(double v) {
  if (std::abs(v) < 1e-12) return "0";
  return fmt::format("{:.4g}", v);
}

const char* kHeader =
    R"(<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" )"
    R"(font-family="Helvetica, Arial, sans-serif" font-size="12">)"
    "\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";

std::string header(int w, int h) {
  return fmt::format(fmt::runtime(kHeader), fmt::arg("w", w), fmt::arg("h", h));
}

// Horizontal grid lines with their labels at about `ticks` nice values of [y0, y1], and the
// plot area's frame; Y maps a value to its pixel row.
template <typename ToPixel>
void y_grid_and_frame(std::string& svg, double left, double top, double pw, double ph, double y0, double y1,
                      int ticks, const ToPixel& Y) {
  const double ys = tick_step(y1 - y0, ticks);
  for (double v = std::ceil(y0 / ys) * ys; v <= y1 + 1e-9 * ys; v += ys) {
    svg += fmt::format("<line x1=\"{0}\" y1=\"{1:.1f}\" x2=\"{2}\" y2=\"{1:.1f}\" stroke=\"#eeeeee\"/>", left,
                       Y(v), left + pw);
    svg += fmt::format("<text x=\"{}\" y=\"{:.1f}\" text-anchor=\"end\">{}</text>\n", left - 6, Y(v) + 4,
                       number(v));
  }
  svg +=
      fmt::format("<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"#444444\"/>\n",
                  left, top, pw, ph);
}

}  // namespace

const char* palette(int i) {
  static const char* kColors[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd",
                                  "#8c564b", "#e377c2", "#17becf", "#7f7f7f", "#bcbd22"};
  return kColors[((i % 10) + 10) % 10];
}

std::string render_bar_chart(const BarChart& chart, int width, int height) {
  const double left = 70, right = 230, top = 34, bottom = 46;
  const double pw = width - left - right, ph = height - top - bottom;
  const double y0 = chart.y_min, y1 = chart.y_max > chart.y_min ? chart.y_max : chart.y_min + 1.0;
  auto Y = [&](double y) { return top + (1.0 - (std::clamp(y, y0, y1) - y0) / (y1 - y0)) * ph; };
  std::string svg = header(width, height);
  svg += fmt::format("<text x=\"{}\" y=\"20\" font-size=\"14\" font-weight=\"bold\">{}</text>\n", left,
                     xml_escape(chart.title));
  y_grid_and_frame(svg, left, top, pw, ph, y0, y1, 5, Y);
  svg += fmt::format("<text transform=\"translate(16,{}) rotate(-90)\" text-anchor=\"middle\">{}</text>\n",
                     top + ph / 2, xml_escape(chart.y_label));
  const std::size_t groups = std::max<std::size_t>(1, chart.categories.size());
  const std::size_t bars = std::max<std::size_t>(1, chart.series.size());
  const double group_w = pw / static_cast<double>(groups), bar_w = 0.8 * group_w / static_cast<double>(bars);
  for (std::size_t g = 0; g < chart.categories.size(); ++g) {
    const double gx = left + group_w * static_cast<double>(g) + 0.1 * group_w;
    svg += fmt::format("<text x=\"{:.1f}\" y=\"{}\" text-anchor=\"middle\">{}</text>\n", gx + 0.4 * group_w,
                       top + ph + 16, xml_escape(chart.categories[g]));
    for (std::size_t k = 0; k < chart.series.size(); ++k) {
      const auto& s = chart.series[k];
      if (g >= s.value.size() || !std::isfinite(s.value[g])) continue;
      const double x = gx + bar_w * static_cast<double>(k), yv = Y(s.value[g]);
      svg += fmt::format(
          "<rect class=\"bar\" x=\"{:.1f}\" y=\"{:.1f}\" width=\"{:.1f}\" height=\"{:.1f}\" "
          "fill=\"{}\"><title>{}: "
          "{}</title></rect>\n",
          x, yv, 0.9 * bar_w, Y(y0) - yv, palette(static_cast<int>(k)), xml_escape(s.label),
          number(s.value[g]));
      if (g < s.low.size() && g < s.high.size() && std::isfinite(s.low[g]) && std::isfinite(s.high[g])) {
        const double cx = x + 0.45 * bar_w, lo = Y(s.low[g]), hi = Y(s.high[g]);
        svg += fmt::format(
            "<path class=\"error-bar\" "
            "d=\"M{0:.1f},{1:.1f}V{2:.1f}M{3:.1f},{1:.1f}H{4:.1f}M{3:.1f},{2:.1f}H{4:.1f}\" "
            "stroke=\"#222222\" fill=\"none\"/>\n",
            cx, lo, hi, cx - 0.2 * bar_w, cx + 0.2 * bar_w);
      }
    }
  }
  for (std::size_t k = 0; k < chart.series.size(); ++k) {
    const double ly = top + 10 + 18 * static_cast<double>(k);
    // Past the palette's ten colours, the same colours lighter.
    svg += fmt::format("<rect x=\"{}\" y=\"{}\" width=\"14\" height=\"10\" fill=\"{}\" fill-opacity=\"{}\"/>",
                       left + pw + 12, ly - 6, palette(static_cast<int>(k)), k < 10 ? 1.0 : 0.45);
    svg += fmt::format("<text x=\"{}\" y=\"{}\">{}</text>\n", left + pw + 32, ly + 4,
                       xml_escape(chart.series[k].label));
  }
  return svg + "</svg>\n";
}

std::string render_line_plot(const LinePlot& plot, int width, int height) {
  const double left = 70, right = 170, top = 34, bottom = 46;
  const double pw = width - left - right, ph = height - top - bottom;
  double x0 = std::numeric_limits<double>::infinity(), x1 = -x0, y0 = x0, y1 = -x0;
  for (const Series& s : plot.series) {
    for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
      x0 = std::min(x0, s.x[i]);
      x1 = std::max(x1, s.x[i]);
      y0 = std::min(y0, s.y[i]);
      y1 = std::max(y1, s.y[i]);
    }
  }
  for (const HorizontalLine& l : plot.lines) {
    y0 = std::min(y0, l.y);
    y1 = std::max(y1, l.y);
  }
  if (!std::isfinite(x0)) x0 = 0, x1 = 1;
  if (!std::isfinite(y0)) y0 = 0, y1 = 1;
  if (plot.y_min) y0 = *plot.y_min;
  if (plot.y_max) y1 = *plot.y_max;
  if (x1 - x0 < 1e-12) x1 = x0 + 1;
  if (y1 - y0 < 1e-12) y0 -= 0.5, y1 += 0.5;
  const double pad = 0.05 * (y1 - y0);
  if (!plot.y_min) y0 -= pad;
  if (!plot.y_max) y1 += pad;
  auto X = [&](double x) { return left + (x - x0) / (x1 - x0) * pw; };
  auto Y = [&](double y) { return top + (1.0 - (y - y0) / (y1 - y0)) * ph; };

  std::string svg = header(width, height);
  svg += fmt::format("<text x=\"{}\" y=\"20\" font-size=\"14\" font-weight=\"bold\">{}</text>\n", left,
                     xml_escape(plot.title));
  // Grid and ticks.
  const double xs = tick_step(x1 - x0, 8);
  for (double v = std::ceil(x0 / xs) * xs; v <= x1 + 1e-9 * xs; v += xs) {
    svg += fmt::format("<line x1=\"{0:.1f}\" y1=\"{1}\" x2=\"{0:.1f}\" y2=\"{2}\" stroke=\"#eeeeee\"/>", X(v),
                       top, top + ph);
    svg += fmt::format("<text x=\"{:.1f}\" y=\"{}\" text-anchor=\"middle\">{}</text>\n", X(v), top + ph + 16,
                       number(v));
  }
  y_grid_and_frame(svg, left, top, pw, ph, y0, y1, 6, Y);
  svg += fmt::format("<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">{}</text>\n", left + pw / 2, height - 10,
                     xml_escape(plot.x_label));
  svg += fmt::format("<text transform=\"translate(16,{}) rotate(-90)\" text-anchor=\"middle\">{}</text>\n",
                     top + ph / 2, xml_escape(plot.y_label));
  svg +=
      fmt::format("<clipPath id=\"plot\"><rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\"/></clipPath>\n",
                  left, top, pw, ph);
  int legend_row = 0;
  auto legend = [&](const std::string& color, const std::string& text, bool dashed) {
    const double ly = top + 10 + 18 * legend_row++;
    svg +=
        fmt::format("<line x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"{}\" stroke-width=\"2\"{}/>",
                    left + pw + 12, ly, left + pw + 36, ly, color, dashed ? " stroke-dasharray=\"6 4\"" : "");
    svg += fmt::format("<text x=\"{}\" y=\"{}\">{}</text>\n", left + pw + 42, ly + 4, xml_escape(text));
  };
  for (const HorizontalLine& l : plot.lines) {
    svg += fmt::format(
        "<line x1=\"{0}\" y1=\"{1:.1f}\" x2=\"{2}\" y2=\"{1:.1f}\" stroke=\"{3}\" stroke-dasharray=\"4 "
        "3\"/>\n",
        left, Y(l.y), left + pw, l.color);
    legend(l.color, l.label, true);
  }
  for (std::size_t k = 0; k < plot.series.size(); ++k) {
    const Series& s = plot.series[k];
    const std::string color = s.color.empty() ? palette(static_cast<int>(k)) : s.color;
    std::string points;
    // Thin out long series to at most ~2000 points per line.
    const std::size_t n = std::min(s.x.size(), s.y.size());
    const std::size_t stride = std::max<std::size_t>(1, n / 2000);
    for (std::size_t i = 0; i < n; i += stride) {
      if (!std::isfinite(s.y[i])) continue;
      points += fmt::format("{:.1f},{:.1f} ", X(s.x[i]), Y(std::clamp(s.y[i], y0, y1)));
    }
    svg += fmt::format(
        "<polyline clip-path=\"url(#plot)\" fill=\"none\" stroke=\"{}\" stroke-width=\"1.6\"{} "
        "points=\"{}\"/>\n",
        color, s.dashed ? " stroke-dasharray=\"6 4\"" : "", points);
    legend(color, s.label, s.dashed);
  }
  svg += "</svg>\n";
  return svg;
}

std::vector<Eigen::Vector2d> convex_hull(std::vector<Eigen::Vector2d> p) {
  std::sort(p.begin(), p.end(),
            [](const auto& a, const auto& b) { return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y()); });
  if (p.size() < 3) return p;
  auto cross = [](const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
  };
  std::vector<Eigen::Vector2d> h(2 * p.size());
  std::size_t k = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    while (k >= 2 && cross(h[k - 2], h[k - 1], p[i]) <= 0) --k;
    h[k++] = p[i];
  }
  for (std::size_t i = p.size() - 1, t = k + 1; i > 0; --i) {
    while (k >= t && cross(h[k - 2], h[k - 1], p[i - 1]) <= 0) --k;
    h[k++] = p[i - 1];
  }
  h.resize(k - 1);
  return h;
}

namespace {

std::string class_attr(const std::string& css_class) {
  return css_class.empty() ? std::string() : fmt::format(" class=\"{}\"", xml_escape(css_class));
}

// The id of the hatch pattern of a colour ("#ff9800" → "hatch-ff9800").
std::string hatch_id(const std::string& color) {
  std::string id = "hatch-";
  for (char c : color) {
    if (std::isalnum(static_cast<unsigned char>(c))) id += c;
  }
  return id;
}

std::string hatch_pattern(const std::string& color) {
  return fmt::format(
      "<pattern id=\"{}\" patternUnits=\"userSpaceOnUse\" width=\"7\" height=\"7\" "
      "patternTransform=\"rotate(45)\">"
      "<line x1=\"0\" y1=\"0\" x2=\"0\" y2=\"7\" stroke=\"{}\" stroke-width=\"2.5\"/></pattern>\n",
      hatch_id(color), color);
}

// A marker's symbol centred at (x, y), half-width s.
std::string symbol_svg(Drawing::Symbol symbol, double x, double y, double s, const std::string& color) {
  if (symbol == Drawing::Symbol::Diamond) {
    return fmt::format(
        "<polygon points=\"{:.2f},{:.2f} {:.2f},{:.2f} {:.2f},{:.2f} {:.2f},{:.2f}\" fill=\"{}\" "
        "stroke=\"#000000\" "
        "stroke-width=\"1.2\"/>",
        x, y - s, x + s, y, x, y + s, x - s, y, color);
  }
  const std::string d = fmt::format("M{:.2f},{:.2f} L{:.2f},{:.2f} M{:.2f},{:.2f} L{:.2f},{:.2f}", x - s,
                                    y - s, x + s, y + s, x - s, y + s, x + s, y - s);
  return fmt::format(
      "<path d=\"{0}\" fill=\"none\" stroke=\"#ffffff\" stroke-width=\"5\" stroke-linecap=\"round\"/>"
      "<path d=\"{0}\" fill=\"none\" stroke=\"{1}\" stroke-width=\"2.5\" stroke-linecap=\"round\"/>",
      d, color);
}

}  // namespace

std::string render_drawing(const Drawing& d, int width, int height) {
  // The legend goes below the view, which keeps its size however long the legend is.
  const double margin = 50, legend_h = 18.0 * static_cast<double>(d.legend.size()) + 8;
  const int total_height = height + static_cast<int>(legend_h);
  double x0 = std::numeric_limits<double>::infinity(), x1 = -x0, y0 = x0, y1 = -x0;
  auto grow = [&](const Eigen::Vector2d& p, double r) {
    x0 = std::min(x0, p.x() - r);
    x1 = std::max(x1, p.x() + r);
    y0 = std::min(y0, p.y() - r);
    y1 = std::max(y1, p.y() + r);
  };
  for (const auto& poly : d.polygons) {
    for (const auto& p : poly.points) grow(p, 0);
  }
  for (const auto& c : d.circles) grow(c.centre, c.radius);
  for (const auto& s : d.strokes) {
    for (const auto& p : s.points) grow(p, 0.5 * s.width_m);
  }
  for (const auto& m : d.markers) grow(m.at, 0);
  if (!std::isfinite(x0)) x0 = -1, x1 = 1, y0 = -1, y1 = 1;
  const double pad = 0.05 * std::max(x1 - x0, y1 - y0) + 1e-3;
  x0 -= pad, x1 += pad, y0 -= pad, y1 += pad;
  const double aw = width - 2 * margin, ah = height - 2 * margin;
  const double scale = std::min(aw / (x1 - x0), ah / (y1 - y0));
  const double ox = margin + 0.5 * (aw - scale * (x1 - x0));
  const double oy = margin + 0.5 * (ah - scale * (y1 - y0));
  auto X = [&](double x) { return ox + (x - x0) * scale; };
  auto Y = [&](double y) { return oy + (y1 - y) * scale; };

  std::string svg = header(width, total_height);
  // Hatch patterns, one per colour used.
  std::vector<std::string> hatches;
  auto need_hatch = [&](const std::string& color) {
    if (std::find(hatches.begin(), hatches.end(), color) == hatches.end()) hatches.push_back(color);
  };
  for (const auto& poly : d.polygons) {
    if (poly.hatched) need_hatch(poly.stroke);
  }
  for (const auto& c : d.circles) {
    if (c.hatched) need_hatch(c.stroke);
  }
  for (const auto& l : d.legend) {
    if (l.symbol == Drawing::Symbol::Hatched) need_hatch(l.color);
  }
  if (!hatches.empty()) {
    svg += "<defs>\n";
    for (const auto& c : hatches) svg += hatch_pattern(c);
    svg += "</defs>\n";
  }
  svg += fmt::format("<text x=\"{}\" y=\"22\" font-size=\"14\" font-weight=\"bold\">{}</text>\n", margin,
                     xml_escape(d.title));
  // Axes with metre ticks.
  const double step = tick_step(std::max(x1 - x0, y1 - y0), 6);
  for (double v = std::ceil(x0 / step) * step; v <= x1; v += step) {
    svg +=
        fmt::format("<line x1=\"{0:.1f}\" y1=\"{1:.1f}\" x2=\"{0:.1f}\" y2=\"{2:.1f}\" stroke=\"#f0f0f0\"/>",
                    X(v), Y(y0), Y(y1));
    svg += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" text-anchor=\"middle\" fill=\"#666\">{}</text>\n",
                       X(v), Y(y0) + 14, number(v));
  }
  for (double v = std::ceil(y0 / step) * step; v <= y1; v += step) {
    svg +=
        fmt::format("<line x1=\"{1:.1f}\" y1=\"{0:.1f}\" x2=\"{2:.1f}\" y2=\"{0:.1f}\" stroke=\"#f0f0f0\"/>",
                    Y(v), X(x0), X(x1));
    svg += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" text-anchor=\"end\" fill=\"#666\">{}</text>\n",
                       X(x0) - 4, Y(v) + 4, number(v));
  }
  svg += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" text-anchor=\"middle\">{}</text>\n", X(0.5 * (x0 + x1)),
                     Y(y0) + 30, xml_escape(d.x_label));
  svg += fmt::format(
      "<text transform=\"translate({:.1f},{:.1f}) rotate(-90)\" text-anchor=\"middle\">{}</text>\n",
      X(x0) - 34, Y(0.5 * (y0 + y1)), xml_escape(d.y_label));
  auto outline = [](const std::string& stroke, bool dashed, double px) {
    if (stroke.empty()) return std::string(" stroke=\"none\"");
    return fmt::format(" stroke=\"{}\" stroke-width=\"{:.2f}\"{}", stroke, px,
                       dashed ? " stroke-dasharray=\"6 4\"" : "");
  };
  std::vector<int> layers;
  for (const auto& e : d.polygons) layers.push_back(e.layer);
  for (const auto& e : d.circles) layers.push_back(e.layer);
  for (const auto& e : d.strokes) layers.push_back(e.layer);
  for (const auto& e : d.markers) layers.push_back(e.layer);
  std::sort(layers.begin(), layers.end());
  layers.erase(std::unique(layers.begin(), layers.end()), layers.end());
  for (const int layer : layers) {
    for (const auto& poly : d.polygons) {
      if (poly.layer != layer) continue;
      std::string pts;
      for (const auto& p : poly.points) pts += fmt::format("{:.2f},{:.2f} ", X(p.x()), Y(p.y()));
      svg += fmt::format("<polygon{} points=\"{}\" fill=\"{}\" fill-opacity=\"{}\"{}/>\n",
                         class_attr(poly.css_class), pts, poly.fill.empty() ? "none" : poly.fill,
                         poly.opacity, outline(poly.stroke, poly.dashed, poly.stroke_px));
      if (poly.hatched) {
        svg += fmt::format("<polygon{} points=\"{}\" fill=\"url(#{})\" stroke=\"none\"/>\n",
                           class_attr(poly.css_class), pts, hatch_id(poly.stroke));
      }
    }
    for (const auto& c : d.circles) {
      if (c.layer != layer) continue;
      const double cx = X(c.centre.x()), cy = Y(c.centre.y()), r = c.radius * scale;
      svg += fmt::format(
          "<circle{} cx=\"{:.2f}\" cy=\"{:.2f}\" r=\"{:.2f}\" fill=\"{}\" fill-opacity=\"{}\"{}/>\n",
          class_attr(c.css_class), cx, cy, r, c.fill.empty() ? "none" : c.fill, c.opacity,
          outline(c.stroke, c.dashed, c.stroke_px));
      if (c.hatched) {
        svg += fmt::format(
            "<circle{} cx=\"{:.2f}\" cy=\"{:.2f}\" r=\"{:.2f}\" fill=\"url(#{})\" stroke=\"none\"/>\n",
            class_attr(c.css_class), cx, cy, r, hatch_id(c.stroke));
      }
    }
    for (const auto& s : d.strokes) {
      if (s.layer != layer) continue;
      std::string pts;
      for (const auto& p : s.points) pts += fmt::format("{:.2f},{:.2f} ", X(p.x()), Y(p.y()));
      const double w = s.width_m > 0 ? s.width_m * scale : s.width_px;
      svg += fmt::format(
          "<polyline{} points=\"{}\" fill=\"none\" stroke=\"{}\" stroke-width=\"{:.2f}\" "
          "stroke-linecap=\"round\" "
          "stroke-linejoin=\"round\" stroke-opacity=\"{}\"{}/>\n",
          class_attr(s.css_class), pts, s.color, w, s.opacity, s.dashed ? " stroke-dasharray=\"6 4\"" : "");
    }
    for (const auto& m : d.markers) {
      if (m.layer != layer) continue;
      svg += fmt::format("<g{}><title>{}</title>{}</g>\n", class_attr(m.css_class), xml_escape(m.title),
                         symbol_svg(m.symbol, X(m.at.x()), Y(m.at.y()), m.size_px, m.color));
    }
  }
  for (const auto& l : d.labels) {
    svg += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" fill=\"#333\">{}</text>\n", X(l.at.x()) + 4,
                       Y(l.at.y()) - 4, xml_escape(l.text));
  }
  double ly = height + 4;
  for (const auto& e : d.legend) {
    using Symbol = Drawing::Symbol;
    std::string key;
    switch (e.symbol) {
      case Symbol::Swatch:
        key = fmt::format("<rect x=\"{}\" y=\"{:.1f}\" width=\"14\" height=\"10\" fill=\"{}\"/>", margin, ly,
                          e.color);
        break;
      case Symbol::Hatched:
        key = fmt::format(
            "<rect x=\"{0}\" y=\"{1:.1f}\" width=\"14\" height=\"10\" fill=\"{2}\" fill-opacity=\"0.35\" "
            "stroke=\"{2}\" "
            "stroke-width=\"1.5\" stroke-dasharray=\"3 2\"/><rect x=\"{0}\" y=\"{1:.1f}\" width=\"14\" "
            "height=\"10\" "
            "fill=\"url(#{3})\"/>",
            margin, ly, e.color, hatch_id(e.color));
        break;
      case Symbol::Line:
      case Symbol::DashedLine:
        key = fmt::format(
            "<line x1=\"{}\" y1=\"{:.1f}\" x2=\"{}\" y2=\"{:.1f}\" stroke=\"{}\" stroke-width=\"2.5\"{}/>",
            margin, ly + 5, margin + 14, ly + 5, e.color,
            e.symbol == Symbol::DashedLine ? " stroke-dasharray=\"4 2\"" : "");
        break;
      case Symbol::Cross:
      case Symbol::Diamond:
        key = symbol_svg(e.symbol, margin + 7, ly + 5, 5, e.color);
        break;
    }
    svg += fmt::format("<g class=\"legend\">{}<text x=\"{}\" y=\"{:.1f}\">{}</text></g>\n", key, margin + 20,
                       ly + 9, xml_escape(e.text));
    ly += 18;
  }
  svg += "</svg>\n";
  return svg;
}

}  // namespace nullspace::apps
