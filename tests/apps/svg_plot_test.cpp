// The SVG writers: convex hulls, and documents that are well-formed XML with the content asked.
#include "apps/svg_plot.hpp"

#include <gtest/gtest.h>
#include <tinyxml.h>

#include <random>

namespace nullspace::apps {
namespace {

TEST(SvgPlot, ConvexHullOfASquareWithInteriorPoints) {
  std::vector<Eigen::Vector2d> pts = {{0, 0}, {1, 0}, {1, 1}, {0, 1}, {0.5, 0.5}, {0.2, 0.7}, {1, 0.5}};
  const auto hull = convex_hull(pts);
  ASSERT_EQ(hull.size(), 4u);
  double area = 0;
  for (std::size_t i = 0; i < hull.size(); ++i) {
    const auto& a = hull[i];
    const auto& b = hull[(i + 1) % hull.size()];
    area += a.x() * b.y() - b.x() * a.y();
  }
  EXPECT_NEAR(0.5 * area, 1.0, 1e-12);  // counter-clockwise, unit area
}

TEST(SvgPlot, HullContainsEveryPoint) {
  std::mt19937 rng(3);
  std::normal_distribution<double> n(0, 1);
  std::vector<Eigen::Vector2d> pts(200);
  for (auto& p : pts) p = {n(rng), n(rng)};
  const auto hull = convex_hull(pts);
  for (const auto& p : pts) {
    for (std::size_t i = 0; i < hull.size(); ++i) {
      const Eigen::Vector2d e = hull[(i + 1) % hull.size()] - hull[i];
      const Eigen::Vector2d r = p - hull[i];
      EXPECT_GE(e.x() * r.y() - e.y() * r.x(), -1e-12);
    }
  }
}

TEST(SvgPlot, LinePlotIsWellFormed) {
  LinePlot plot;
  plot.title = "clearance <m> & more";
  plot.series.push_back({"a", {0, 1, 2}, {0.1, 0.2, 0.05}, "", false});
  plot.lines.push_back({0.05, "safety", "#d62728"});
  const std::string svg = render_line_plot(plot);
  TiXmlDocument doc;
  doc.Parse(svg.c_str());
  ASSERT_FALSE(doc.Error()) << doc.ErrorDesc() << "\n" << svg;
  EXPECT_NE(svg.find("clearance &lt;m&gt; &amp; more"), std::string::npos);
  EXPECT_NE(svg.find("<polyline"), std::string::npos);
}

TEST(SvgPlot, DrawingIsWellFormed) {
  Drawing d;
  d.title = "top view";
  d.polygons.push_back({{{0, 0}, {1, 0}, {1, 1}}, "#cccccc", "#333333", 1.0});
  d.circles.push_back({{0.5, 0.5}, 0.1, "#ff0000", "", 0.5});
  d.strokes.push_back({{{0, 0}, {0.3, 0.4}}, "#0000ff", 0.05, 1.5, false, 1.0});
  d.legend.push_back({"#0000ff", "robot"});
  const std::string svg = render_drawing(d);
  TiXmlDocument doc;
  doc.Parse(svg.c_str());
  ASSERT_FALSE(doc.Error()) << doc.ErrorDesc() << "\n" << svg;
  EXPECT_NE(svg.find("<circle"), std::string::npos);
}

TEST(SvgPlot, DrawingLayersHatchingAndMarkers) {
  Drawing d;
  // Declared top layer first: the layer, not the order of the lists, decides what is on top.
  d.polygons.push_back({{{0, 0}, {1, 0}, {1, 1}}, "", "#e65100", 1.0, 2, "on-top", false, true, 2.0});
  d.strokes.push_back({{{0, 0}, {1, 1}}, "#0000ff", 0.1, 1.5, false, 0.5, 1, "middle"});
  d.circles.push_back({{0.5, 0.5}, 0.2, "#ff9800", "#e65100", 0.4, 0, "below", true});
  d.markers.push_back(
      {{0.2, 0.3}, Drawing::Symbol::Cross, "#b71c1c", "first contact <here>", 3, "marker-contact"});
  d.legend.push_back({"#e65100", "unknown obstacle", Drawing::Symbol::Hatched});
  d.legend.push_back({"#b71c1c", "first contact", Drawing::Symbol::Cross});
  const std::string svg = render_drawing(d);
  TiXmlDocument doc;
  doc.Parse(svg.c_str());
  ASSERT_FALSE(doc.Error()) << doc.ErrorDesc() << "\n" << svg;
  const auto below = svg.find("class=\"below\""), middle = svg.find("class=\"middle\""),
             top = svg.find("class=\"on-top\""), marker = svg.find("class=\"marker-contact\"");
  ASSERT_NE(below, std::string::npos);
  ASSERT_NE(middle, std::string::npos);
  ASSERT_NE(top, std::string::npos);
  ASSERT_NE(marker, std::string::npos);
  EXPECT_LT(below, middle);
  EXPECT_LT(middle, top);
  EXPECT_LT(top, marker);
  EXPECT_NE(svg.find("<pattern id=\"hatch-e65100\""), std::string::npos);
  EXPECT_NE(svg.find("fill=\"url(#hatch-e65100)\""), std::string::npos);
  EXPECT_NE(svg.find("stroke-dasharray"), std::string::npos);  // the dashed outline
  EXPECT_NE(svg.find("<title>first contact &lt;here&gt;</title>"), std::string::npos);
  EXPECT_NE(svg.find(">first contact</text>"), std::string::npos);
}

}  // namespace
}  // namespace nullspace::apps
