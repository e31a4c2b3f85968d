// The SVG writers: convex hulls, and documents that are well-formed XML with the content asked.
#include "apps/svg_plot.hpp"

#include <gtest/gtest.h>
#include <tinyxml.h>

#include <random>
#include <set>

#include "apps/run_outputs.hpp"
#include "nullspace/models/kinematics.hpp"
#include "test_util.hpp"

namespace nullspace::apps {
namespace {
using namespace episode;  // the record under test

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

// The scene views of a run: built from a made-up record on the shipped scenes.
class SceneViewTest : public ::testing::Test {
 protected:
  static RunRecord record(const Scene& scene, int steps) {
    RunRecord r;
    r.scene = scene.name;
    r.strategy = "hybrid";
    RobotData data(scene.model);
    for (int k = 0; k < steps; ++k) {
      RunSample s;
      s.t = 0.01 * k;
      const double a = static_cast<double>(k) / (steps - 1);
      s.q = (1.0 - a) * scene.robot.start + a * scene.goal.joints;
      s.qd = Eigen::VectorXd::Zero(scene.model.dof());
      forward_kinematics(scene.model, data, s.q);
      s.p_op = scene.operational_point(data).p;
      r.samples.push_back(s);
      r.planned_op_path.push_back(s.p_op + Eigen::Vector3d(0, 0, 0.05));
    }
    return r;
  }
};

TEST_F(SceneViewTest, UnknownObstaclesOnTopHatchedAndMarkersInTheLegend) {
  const Scene scene = load_scene(test::source_path("world/scenes/surprise.yaml"));
  RunRecord r = record(scene, 50);
  {
    const std::string svg = render_drawing(scene_view(r, scene, true));
    EXPECT_EQ(svg.find("marker-contact"), std::string::npos) << "no contact, no marker";
    EXPECT_EQ(svg.find("marker-stop"), std::string::npos);
  }
  ContactEvent contact;
  contact.t = 0.2;
  contact.body = 4;
  contact.obstacle = scene.world.find("surprise_box");
  contact.depth = 0.003;
  contact.point = scene.world.obstacles[contact.obstacle].X_WO.p;
  r.first_contact = r.deepest_contact = contact;
  StopEvent stop;
  stop.t = 0.3;
  stop.body = 5;
  stop.obstacle = scene.world.find("table");
  stop.distance = 0.0049;
  stop.point = r.samples[30].p_op;
  stop.p_op = r.samples[30].p_op;
  r.stop = stop;
  for (const bool top : {true, false}) {
    const std::string svg = render_drawing(scene_view(r, scene, top));
    TiXmlDocument doc;
    doc.Parse(svg.c_str());
    ASSERT_FALSE(doc.Error()) << doc.ErrorDesc();
    // The unknown box: hatched, and outlined (dashed) after every robot element.
    EXPECT_NE(svg.find("class=\"obstacle-unknown\""), std::string::npos);
    EXPECT_NE(svg.find("url(#hatch-"), std::string::npos);
    const auto last_robot = svg.rfind("class=\"robot\"");
    const auto unknown_edge = svg.find("class=\"obstacle-unknown-edge\"");
    ASSERT_NE(last_robot, std::string::npos);
    ASSERT_NE(unknown_edge, std::string::npos);
    EXPECT_LT(last_robot, unknown_edge) << "the unknown obstacle must not hide under the robot";
    // The planned path over the executed one.
    const auto executed = svg.find("class=\"executed-path\""), planned = svg.find("class=\"planned-path\"");
    ASSERT_NE(executed, std::string::npos);
    ASSERT_NE(planned, std::string::npos);
    EXPECT_LT(executed, planned);
    // Both events marked, and named in the legend.
    EXPECT_NE(svg.find("class=\"marker-contact\""), std::string::npos);
    EXPECT_NE(svg.find("class=\"marker-stop\""), std::string::npos);
    EXPECT_NE(svg.find("first contact at 0.200 s: link '" + scene.model.bodies()[4].name +
                       "', obstacle 'surprise_box'"),
              std::string::npos);
    EXPECT_NE(svg.find("protective stop at 0.300 s: link '" + scene.model.bodies()[5].name +
                       "' 4.9 mm from obstacle 'table'"),
              std::string::npos);
    EXPECT_NE(svg.find(">unknown obstacle (hatched, dashed outline)</text>"), std::string::npos);
  }
}

TEST_F(SceneViewTest, MovingObstacleAtSeveralInstantsAlongItsPath) {
  const Scene scene = load_scene(test::source_path("world/scenes/crossing.yaml"));
  const RunRecord r = record(scene, 400);  // 4 s: the ball passes three waypoints
  const std::string svg = render_drawing(scene_view(r, scene, true));
  // The ball (a sphere: one circle per instant, fill and outline) at distinct places.
  std::set<std::string> centres;
  for (auto at = svg.find("obstacle-unknown-edge obstacle-moving"); at != std::string::npos;
       at = svg.find("obstacle-unknown-edge obstacle-moving", at + 1)) {
    const auto cx = svg.find("cx=\"", at), cy = svg.find("cy=\"", at);
    centres.insert(svg.substr(cx, svg.find('"', cx + 4) - cx) + svg.substr(cy, svg.find('"', cy + 4) - cy));
  }
  EXPECT_GE(centres.size(), 4u) << "more than the first and last instants";
  EXPECT_NE(svg.find("class=\"obstacle-path\""), std::string::npos);
  EXPECT_NE(svg.find("stroke-dasharray"), std::string::npos);
}

}  // namespace
}  // namespace nullspace::apps
