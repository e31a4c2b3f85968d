// Octomap sensing: the depth sensor perceives what is in its view and nothing else (not what
// is outside the field of view, hidden behind another obstacle, beyond its range, or the
// robot itself), forgets where a moving obstacle was, and the pairs it gives are within the
// documented voxel bound of the exact ones. The `sensing:` section is validated strictly.
#include "nullspace/world/sensing.hpp"

#include <gtest/gtest.h>
#include <octomap/OcTree.h>

#include <cstdlib>
#include <cstring>
#include <random>

#include "allocation_counter.hpp"
#include "nullspace/models/error.hpp"
#include "nullspace/world/distance_field.hpp"
#include "nullspace/world/scene.hpp"
#include "nullspace/world/simulation.hpp"
#include "test_util.hpp"

namespace nullspace {
namespace {

Obstacle sphere(const std::string& name, const Eigen::Vector3d& c, double r) {
  Obstacle o;
  o.name = name;
  o.shape = ObstacleShape::Sphere;
  o.radius = r;
  o.X_WO.p = c;
  return o;
}

Obstacle box(const std::string& name, const Eigen::Vector3d& c, const Eigen::Vector3d& size) {
  Obstacle o;
  o.name = name;
  o.shape = ObstacleShape::Box;
  o.size = size;
  o.X_WO.p = c;
  return o;
}

// A sensor at p looking along +x of the world, rotated by yaw about z and then pitched down.
SimulationOptions octomap_options(const Eigen::Vector3d& p, double yaw = 0.0, double pitch = 0.0) {
  SimulationOptions opt;
  opt.sensing.mode = SensingMode::Octomap;
  opt.sensing.X_WS = Transform::from_xyz_rpy(p, Eigen::Vector3d(0.0, pitch, yaw));
  opt.sensing.fov_h_deg = 60.0;
  opt.sensing.fov_v_deg = 45.0;
  opt.sensing.width_px = 160;
  opt.sensing.height_px = 120;
  opt.sensing.range = 2.0;
  opt.sensing.rate_hz = 20.0;
  opt.sensing.voxel = 0.02;
  opt.sensing.bounds_min = Eigen::Vector3d(-1.0, -1.0, -0.05);
  opt.sensing.bounds_max = Eigen::Vector3d(1.5, 1.0, 1.5);
  return opt;
}

bool occupied_at(const octomap::OcTree& tree, const Eigen::Vector3d& p) {
  const octomap::OcTreeNode* n = tree.search(p.x(), p.y(), p.z());
  return n != nullptr && tree.isNodeOccupied(n);
}

// For each obstacle shape in view: every octomap pair is no closer than the exact distance less
// the bound, and where the exact closest point faces the sensor it is no farther than the exact
// distance plus the bound.
void check_against_exact(const Obstacle& obstacle, int& compared, int& upper_checked) {
  const RobotModel model = RobotModel::from_urdf_file(test::source_path("models/urdf/lwr4.urdf"));
  const Eigen::Vector3d sensor_p(-0.3, 0.0, 0.9);
  SimulationOptions oct = octomap_options(sensor_p, 0.0, 0.35);
  oct.sensing.bounds_min = Eigen::Vector3d(-0.4, -0.6, 0.0);  // a small field keeps the test quick
  oct.sensing.bounds_max = Eigen::Vector3d(1.0, 0.6, 1.2);
  Simulation exact(model, {obstacle}, {});
  Simulation perceived(model, {obstacle}, oct);
  const double bound = oct.sensing.quantization_bound();
  std::vector<ProximityPair> pe, po;
  pe.reserve(64);
  po.reserve(64);
  std::mt19937 rng(11);
  for (int trial = 0; trial < 25; ++trial) {
    const Eigen::VectorXd q = test::random_configuration(model, rng, 0.7);
    exact.reset(q, Eigen::VectorXd::Zero(7));
    perceived.reset(q, Eigen::VectorXd::Zero(7));
    ASSERT_GT(perceived.perceived_voxels(0), 0) << "the obstacle in view was not perceived";
    exact.sense(pe);
    perceived.sense(po);
    for (const ProximityPair& p : po) {
      EXPECT_EQ(p.obstacle, 0);
      EXPECT_NEAR(p.normal.norm(), 1.0, 1e-9);
      EXPECT_LT(p.distance, model.num_bodies() > 0 ? exact.options().influence_distance : 0.0);
      const ProximityPair* e = nullptr;
      for (const ProximityPair& x : pe) {
        if (x.body == p.body) e = &x;
      }
      // The exact pair exists whenever the perceived voxels are within the influence distance,
      // since no perceived voxel is closer than the exact distance less the bound.
      const double d_exact = e ? e->distance : exact.ground_truth().distance[p.body];
      EXPECT_GE(p.distance, d_exact - bound - 1e-6) << "body " << p.body << " trial " << trial;
      ++compared;
    }
    for (const ProximityPair& e : pe) {
      const Eigen::Vector3d to_sensor = (sensor_p - e.p_obstacle).normalized();
      if (e.distance <= 0.0 || to_sensor.dot(e.normal) < 0.3)
        continue;  // closest point not facing the sensor
      const ProximityPair* p = nullptr;
      for (const ProximityPair& x : po) {
        if (x.body == e.body) p = &x;
      }
      if (e.distance < exact.options().influence_distance - bound) {
        ASSERT_NE(p, nullptr) << "body " << e.body << " at " << e.distance
                              << " m from a visible obstacle is unseen";
      }
      if (p == nullptr) continue;
      EXPECT_LE(p->distance, e.distance + bound) << "body " << e.body << " trial " << trial;
      // Where the closest point is seen and the rays land less than a voxel apart, the voxel
      // holding it is occupied: no farther than the exact distance, up to the ray spacing.
      const double spacing =
          (sensor_p - e.p_obstacle).norm() * (oct.sensing.fov_h_deg * M_PI / 180.0) / oct.sensing.width_px;
      EXPECT_LE(p->distance, e.distance + spacing) << "body " << e.body << " trial " << trial;
      EXPECT_LE(std::abs(p->distance - e.distance), bound + 1e-6);
      ++upper_checked;
    }
  }
}

TEST(Sensing, SphereInViewIsPerceivedWithinTheVoxelBound) {
  int compared = 0, upper = 0;
  check_against_exact(sphere("ball", {0.45, 0.0, 0.55}, 0.08), compared, upper);
  EXPECT_GE(compared, 20);
  EXPECT_GE(upper, 10);
}

TEST(Sensing, BoxInViewIsPerceivedWithinTheVoxelBound) {
  int compared = 0, upper = 0;
  check_against_exact(box("crate", {0.5, 0.1, 0.45}, {0.12, 0.3, 0.2}), compared, upper);
  EXPECT_GE(compared, 20);
  EXPECT_GE(upper, 10);
}

// A body near two obstacles gets a pair to each, as with the exact sensor: a nearer one does
// not hide the other (the hybrid strategy leaves known obstacles' far pairs out, and must still
// see the unknown one behind). The root body, which cannot move, gets none.
TEST(Sensing, EveryObstacleNearABodyGetsItsOwnPair) {
  const RobotModel model = RobotModel::from_urdf_file(test::source_path("models/urdf/lwr4.urdf"));
  const std::vector<Obstacle> obstacles = {box("wall", {0.22, -0.2, 0.45}, {0.02, 0.2, 0.3}),
                                           sphere("ball", {0.25, 0.2, 0.45}, 0.06)};
  SimulationOptions opt = octomap_options({-0.3, 0.0, 0.5});
  opt.sensing.bounds_min = Eigen::Vector3d(-0.4, -0.6, 0.0);
  opt.sensing.bounds_max = Eigen::Vector3d(0.6, 0.6, 1.2);
  Simulation exact(model, obstacles, {});
  Simulation perceived(model, obstacles, opt);
  exact.reset(Eigen::VectorXd::Zero(7), Eigen::VectorXd::Zero(7));
  perceived.reset(Eigen::VectorXd::Zero(7), Eigen::VectorXd::Zero(7));
  EXPECT_EQ(perceived.max_pairs(), model.num_bodies() * 2);
  std::vector<ProximityPair> pe, po;
  pe.reserve(static_cast<std::size_t>(exact.max_pairs()));
  po.reserve(static_cast<std::size_t>(perceived.max_pairs()));
  exact.sense(pe);
  perceived.sense(po);
  const double bound = opt.sensing.quantization_bound();
  int both = 0, checked = 0;
  for (int body = 0; body < model.num_bodies(); ++body) {
    int seen = 0;
    for (const ProximityPair& p : po) seen += p.body == body;
    both += seen == 2;
  }
  for (const ProximityPair& p : po) EXPECT_NE(p.body, 0) << "a pair on the root body, which cannot move";
  for (const ProximityPair& e : pe) {
    if (e.body == 0 || e.distance >= exact.options().influence_distance - bound) continue;
    const ProximityPair* p = nullptr;
    for (const ProximityPair& x : po)
      if (x.body == e.body && x.obstacle == e.obstacle) p = &x;
    ASSERT_NE(p, nullptr) << "body " << e.body << " has no pair to obstacle " << e.obstacle;
    EXPECT_GE(p->distance, e.distance - bound - 1e-6);
    EXPECT_LE(p->distance, e.distance + bound + 1e-6);
    ++checked;
  }
  EXPECT_GE(both, 1) << "no body saw both obstacles";
  EXPECT_GE(checked, 2);
}

TEST(Sensing, OnlyWhatTheRaysReachIsPerceived) {
  const RobotModel model = RobotModel::from_urdf_file(test::source_path("models/urdf/lwr4.urdf"));
  // Sensor behind the robot looking through it along +x: a wall ahead, a ball hidden behind the
  // wall, a ball beside the sensor outside its field of view, a ball beyond its range.
  const std::vector<Obstacle> obs = {
      box("wall", {1.0, 0.0, 0.5}, {0.04, 0.8, 0.6}), sphere("hidden", {1.25, 0.0, 0.5}, 0.1),
      sphere("aside", {-0.05, 0.5, 0.7}, 0.12), sphere("far", {1.4, 0.0, 1.3}, 0.1)};
  SimulationOptions opt = octomap_options({-0.6, 0.0, 0.5});
  opt.sensing.range = 1.7;
  opt.influence_distance = 0.5;
  Simulation sim(model, obs, opt);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(7);
  q[1] = 0.8;  // lean the arm forward, into the rays
  sim.reset(q, Eigen::VectorXd::Zero(7));
  EXPECT_GT(sim.perceived_voxels(0), 100);
  EXPECT_EQ(sim.perceived_voxels(1), 0) << "a ball behind the wall was perceived";
  EXPECT_EQ(sim.perceived_voxels(2), 0) << "a ball outside the field of view was perceived";
  EXPECT_EQ(sim.perceived_voxels(3), 0) << "a ball beyond the range was perceived";
  // The robot is not an obstacle: every occupied voxel lies on the wall's front face.
  const octomap::OcTree& tree = *sim.perceived_octree();
  long occupied = 0;
  for (auto it = tree.begin_leafs(); it != tree.end_leafs(); ++it) {
    if (!tree.isNodeOccupied(*it)) continue;
    ++occupied;
    EXPECT_NEAR(it.getX(), 0.98, 0.03) << "an occupied voxel off the wall at " << it.getCoordinate();
  }
  EXPECT_GT(occupied, 100);
  // The ball beside the arm is not reported even where it is close to it.
  std::vector<ProximityPair> pairs;
  pairs.reserve(64);
  q.setZero();  // upright, beside the ball aside
  sim.reset(q, Eigen::VectorXd::Zero(7));
  sim.sense(pairs);
  for (const ProximityPair& p : pairs) EXPECT_EQ(p.obstacle, 0);
  SimulationOptions exact_opt;
  exact_opt.influence_distance = opt.influence_distance;
  Simulation exact(model, obs, exact_opt);
  exact.reset(q, Eigen::VectorXd::Zero(7));
  exact.sense(pairs);
  bool aside_near = false;
  for (const ProximityPair& p : pairs) aside_near |= p.obstacle == 2;
  EXPECT_TRUE(aside_near) << "the test pose does not bring the arm near the ball aside";
}

TEST(Sensing, MovingObstacleLeavesNoVoxelsBehind) {
  const RobotModel model = RobotModel::from_urdf_file(test::source_path("models/urdf/lwr4.urdf"));
  Obstacle ball = sphere("ball", {0.7, -0.3, 0.5}, 0.08);
  ball.motion = {{0.0, {0.7, -0.3, 0.5}}, {0.2, {0.7, 0.3, 0.5}}};
  const SimulationOptions opt = octomap_options({-0.3, 0.0, 0.5});
  Simulation sim(model, {ball}, opt);
  sim.reset(Eigen::VectorXd::Zero(7), Eigen::VectorXd::Zero(7));
  const Eigen::Vector3d old_front(0.7 - 0.075, -0.3, 0.5), new_front(0.7 - 0.075, 0.3, 0.5);
  ASSERT_TRUE(occupied_at(*sim.perceived_octree(), old_front));
  EXPECT_FALSE(occupied_at(*sim.perceived_octree(), new_front));
  for (int k = 0; k < 500; ++k) sim.step();  // 0.5 s: ten scans, seven after the ball stopped
  EXPECT_EQ(sim.sensor_scans(), 11);
  EXPECT_FALSE(occupied_at(*sim.perceived_octree(), old_front)) << "the ball's old voxels stayed";
  EXPECT_TRUE(occupied_at(*sim.perceived_octree(), new_front));
  // Nothing occupied remains near the old position.
  const octomap::OcTree& tree = *sim.perceived_octree();
  for (auto it = tree.begin_leafs(); it != tree.end_leafs(); ++it) {
    if (!tree.isNodeOccupied(*it)) continue;
    const Eigen::Vector3d c(it.getX(), it.getY(), it.getZ());
    EXPECT_GT((c - Eigen::Vector3d(0.7, -0.3, 0.5)).norm(), 0.2) << "stale voxel at " << c.transpose();
  }
}

// The online map is kept incrementally (only the voxels whose log-odds change reach the tree,
// only the changed voxels reach the distance transform). At every scan of a trace with two
// moving obstacles and a static one, the perceived grid is exactly the tree's occupied leaves
// in the bounds, and the perceived field is equivalent to the one built from scratch over that grid.
TEST(Sensing, IncrementalMapEqualsTheMapFromScratchAtEveryScan) {
  const RobotModel model = RobotModel::from_urdf_file(test::source_path("models/urdf/lwr4.urdf"));
  Obstacle ball = sphere("ball", {0.7, -0.4, 0.5}, 0.08);
  ball.motion = {{0.0, {0.7, -0.4, 0.5}}, {1.0, {0.6, 0.4, 0.6}}};
  Obstacle lift = box("lift", {0.9, 0.3, 0.2}, {0.1, 0.15, 0.1});
  lift.motion = {{0.2, {0.9, 0.3, 0.2}}, {0.8, {0.9, 0.3, 0.9}}};
  const Obstacle wall = box("wall", {1.2, -0.2, 0.6}, {0.05, 0.6, 0.8});
  SimulationOptions opt = octomap_options({-0.3, 0.0, 0.5});
  opt.sensing.width_px = 80;
  opt.sensing.height_px = 60;
  opt.sensing.bounds_min = Eigen::Vector3d(-0.4, -0.6, 0.0);  // around the obstacles: a quick test
  opt.sensing.bounds_max = Eigen::Vector3d(1.3, 0.6, 1.1);
  Simulation sim(model, {ball, lift, wall}, opt);
  sim.reset(Eigen::VectorXd::Zero(7), Eigen::VectorXd::Zero(7));
  const VoxelGrid shape(opt.sensing.bounds_min, opt.sensing.bounds_max, opt.sensing.voxel);
  int checked = 0, last_scan = -1;
  long most = 0;
  for (int k = 0; k <= 1200; ++k) {
    if (sim.sensor_scans() != last_scan) {
      last_scan = sim.sensor_scans();
      const VoxelGrid& grid = *sim.perceived_grid();
      const DistanceField& field = *sim.perceived_field();
      // The tree's occupied leaves inside the bounds, cell by cell.
      VoxelGrid from_tree = shape;
      const octomap::OcTree& tree = *sim.perceived_octree();
      for (auto it = tree.begin_leafs(); it != tree.end_leafs(); ++it) {
        ASSERT_EQ(it.getDepth(), tree.getTreeDepth()) << "a pruned leaf";
        if (!tree.isNodeOccupied(*it)) continue;
        Eigen::Vector3i cell;
        ASSERT_TRUE(from_tree.cell_of(Eigen::Vector3d(it.getX(), it.getY(), it.getZ()), cell));
        from_tree.set_owner(from_tree.index(cell), 0);
      }
      ASSERT_EQ(from_tree.count(), grid.count()) << "scan " << last_scan;
      for (long i = 0; i < grid.num_cells(); ++i) {
        ASSERT_EQ(from_tree.occupied(i), grid.occupied(i)) << "scan " << last_scan << ", cell " << i;
        if (grid.occupied(i)) {
          ASSERT_LT(grid.owner(i), 3);
        }
      }
      ASSERT_TRUE(field.equivalent(DistanceField(grid, field.max_distance()))) << "scan " << last_scan;
      long per_obstacle = 0;
      for (int o = 0; o < 3; ++o) per_obstacle += sim.perceived_voxels(o);
      EXPECT_EQ(per_obstacle, grid.count());
      most = std::max(most, grid.count());
      ++checked;
    }
    sim.step();
  }
  EXPECT_EQ(checked, 25);  // t = 0, 0.05, ..., 1.2
  EXPECT_GT(most, 100);    // the trace did perceive something
}

TEST(Sensing, ScansFollowTheRate) {
  const RobotModel model = RobotModel::from_urdf_file(test::source_path("models/urdf/lwr4.urdf"));
  SimulationOptions opt = octomap_options({-0.3, 0.0, 0.5});
  opt.sensing.rate_hz = 30.0;
  opt.sensing.width_px = 8;
  opt.sensing.height_px = 6;
  Simulation sim(model, {sphere("ball", {0.6, 0.0, 0.5}, 0.1)}, opt);
  sim.reset(Eigen::VectorXd::Zero(7), Eigen::VectorXd::Zero(7));
  EXPECT_EQ(sim.sensor_scans(), 1);
  for (int k = 0; k < 1000; ++k) sim.step();
  EXPECT_EQ(sim.sensor_scans(), 31);  // t = 0, 1/30, ..., 30/30
  Simulation exact(model, {sphere("ball", {0.6, 0.0, 0.5}, 0.1)}, {});
  EXPECT_EQ(exact.sensor_scans(), 0);
  EXPECT_EQ(exact.perceived_octree(), nullptr);
}

TEST(Sensing, SenseBetweenScansDoesNotAllocate) {
  const RobotModel model = RobotModel::from_urdf_file(test::source_path("models/urdf/lwr4.urdf"));
  SimulationOptions opt = octomap_options({-0.3, 0.0, 0.9}, 0.0, 0.35);
  opt.influence_distance = 0.6;
  opt.sensing.width_px = 40;
  opt.sensing.height_px = 30;
  Simulation sim(model, {sphere("ball", {0.45, 0.0, 0.55}, 0.08)}, opt);
  sim.reset(Eigen::VectorXd::Constant(7, 0.3), Eigen::VectorXd::Zero(7));
  std::vector<ProximityPair> pairs;
  pairs.reserve(64);
  long sensed = 0, allocations = 0;
  for (int k = 0; k < 120; ++k) {
    sim.step();
    const long before = test::allocation_count();
    sim.sense(pairs);
    allocations += test::allocation_count() - before;
    sensed += static_cast<long>(pairs.size());
  }
  EXPECT_GT(sensed, 0);
  EXPECT_EQ(allocations, 0);
}

// The control loop's side of the simulation with mesh hulls (the real Panda, Bullet convex hulls
// and GJK against its pieces): exact sensing, the command and the step allocate nothing.
TEST(Sensing, ExactSensingAndStepWithMeshHullsDoNotAllocate) {
  const RobotModel model = RobotModel::from_urdf_file(test::source_path("robots/real/panda_arm.urdf"));
  Obstacle ball = sphere("ball", {0.5, -0.3, 0.5}, 0.06);
  ball.motion = {{0.0, {0.5, -0.3, 0.5}}, {0.5, {0.4, 0.3, 0.5}}};
  SimulationOptions opt;
  opt.influence_distance = 0.4;
  Simulation sim(model, {ball, box("crate", {0.45, 0.2, 0.25}, {0.2, 0.2, 0.1})}, opt);
  Eigen::VectorXd q0(7);
  q0 << 0, -0.3, 0, -2.2, 0, 2.0, 0.8;
  sim.reset(q0, Eigen::VectorXd::Zero(7));
  std::vector<ProximityPair> pairs;
  pairs.reserve(64);
  Eigen::VectorXd command(7);
  long sensed = 0, allocations = 0;
  for (int k = 0; k < 400; ++k) {
    for (int i = 0; i < 7; ++i) command[i] = 0.3 * std::sin(0.005 * k + i);
    const long before = test::allocation_count();
    sim.set_command(command);
    sim.step();
    sim.sense(pairs);
    allocations += test::allocation_count() - before;
    sensed += static_cast<long>(pairs.size());
  }
  EXPECT_GT(sensed, 400);
  EXPECT_EQ(allocations, 0);
}

TEST(Sensing, SameInputsSameOutput) {
  const RobotModel model = RobotModel::from_urdf_file(test::source_path("models/urdf/lwr4.urdf"));
  Obstacle ball = sphere("ball", {0.5, -0.4, 0.6}, 0.07);
  ball.motion = {{0.0, {0.5, -0.4, 0.6}}, {0.4, {0.4, 0.3, 0.6}}};
  const Obstacle crate = box("crate", {0.55, 0.2, 0.3}, {0.2, 0.2, 0.1});
  auto run = [&] {
    SimulationOptions opt = octomap_options({-0.3, 0.0, 0.9}, 0.0, 0.35);
    opt.influence_distance = 0.6;
    opt.sensing.bounds_min = Eigen::Vector3d(-0.4, -0.6, 0.0);
    opt.sensing.bounds_max = Eigen::Vector3d(1.0, 0.6, 1.2);
    Simulation sim(model, {ball, crate}, opt);
    sim.reset(Eigen::VectorXd::Constant(7, 0.3), Eigen::VectorXd::Zero(7));
    std::vector<ProximityPair> pairs;
    pairs.reserve(64);
    std::vector<double> trace;
    for (int k = 0; k < 400; ++k) {
      sim.set_command(Eigen::VectorXd::Constant(7, 0.4 * std::sin(0.01 * k)));
      sim.step();
      sim.sense(pairs);
      for (const ProximityPair& p : pairs) {
        trace.push_back(p.body);
        trace.push_back(p.obstacle);
        trace.push_back(p.distance);
        for (int i = 0; i < 3; ++i) trace.push_back(p.p_obstacle[i]);
      }
    }
    return trace;
  };
  const auto a = run();
  const auto b = run();
  ASSERT_EQ(a.size(), b.size());
  EXPECT_GT(a.size(), 100u);
  EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(double)), 0);
}

std::string scene_with(const std::string& sensing) {
  return "robot:\n  urdf: " + test::source_path("models/urdf/panda.urdf") +
         "\n  start: [0, -0.3, 0, -2.2, 0, 2.0, 0.8]\ngoal: {joints: [0, -0.3, 0, -2.2, 0, 2.0, 0.8]}\n"
         "world: {bounds: {min: [-1, -1, 0], max: [1, 1, 1.5]}, resolution: 0.04}\n" +
         sensing;
}

TEST(Sensing, SceneSectionIsReadWithDefaults) {
  const Scene none = load_scene_from_string(scene_with(""), "none.yaml");
  const SensingSettings d = sensing_from_scene(none);
  EXPECT_EQ(d.mode, SensingMode::Exact);
  EXPECT_DOUBLE_EQ(d.voxel, 0.04);  // the world's resolution
  const Scene s = load_scene_from_string(
      scene_with(
          "sensing:\n  mode: octomap\n  sensor: {xyz: [1.2, 0, 1.0], rpy: [0, 0.5, 3.14159]}\n"
          "  fov_deg: [70, 50]\n  resolution_px: [64, 48]\n  range_m: 2.5\n  rate_hz: 15\n  voxel_m: 0.03\n"),
      "s.yaml");
  const SensingSettings v = sensing_from_scene(s);
  EXPECT_EQ(v.mode, SensingMode::Octomap);
  EXPECT_DOUBLE_EQ(v.X_WS.p.x(), 1.2);
  EXPECT_DOUBLE_EQ(v.fov_h_deg, 70.0);
  EXPECT_DOUBLE_EQ(v.fov_v_deg, 50.0);
  EXPECT_EQ(v.width_px, 64);
  EXPECT_EQ(v.height_px, 48);
  EXPECT_DOUBLE_EQ(v.range, 2.5);
  EXPECT_DOUBLE_EQ(v.rate_hz, 15.0);
  EXPECT_DOUBLE_EQ(v.voxel, 0.03);
  EXPECT_DOUBLE_EQ(v.bounds_max.z(), 1.5);
}

TEST(Sensing, BadSectionGivesOneLineError) {
  struct Case {
    std::string section, expected;
  };
  const std::vector<Case> cases = {
      {"sensing:\n  mode: octomap\n  sensor: {xyz: [0, 0, 1]}\n  rang_m: 2\n",
       "bad.yaml:9:3: sensing: unknown key 'rang_m' (expected one of: mode, sensor, fov_deg, resolution_px, "
       "range_m, rate_hz, voxel_m)"},
      {"sensing: {mode: lidar}\n", "bad.yaml:6:17: sensing.mode: unknown value 'lidar'"},
      {"sensing: {mode: octomap}\n", "bad.yaml:6:10: sensing: missing required key 'sensor'"},
      {"sensing: {rate_hz: fast}\n", "bad.yaml:6:20: sensing.rate_hz: expected a number"},
      {"sensing: {fov_deg: [60]}\n", "bad.yaml:6:20: sensing.fov_deg: 1 value, expected 2"},
      {"sensing: {resolution_px: [64, 4.5]}\n",
       "bad.yaml:6:31: sensing.resolution_px[1]: 4.5 is not a pixel count"},
      {"sensing: {sensor: {xyz: [0, 0]}}\n", "bad.yaml:6:25: sensing.sensor.xyz: 2 values, expected 3"},
      {"sensing: {voxel_m: -0.1}\n", "bad.yaml:6:20: sensing.voxel_m: must be positive"},
      {"sensing: {mode: octomap, sensor: {}, voxel_m: 0.004}\n",
       "bad.yaml:6:47: sensing.voxel_m: a voxel of 0.004 m gives a perceived-map grid of"},
  };
  for (const Case& c : cases) {
    try {
      const Scene s = load_scene_from_string(scene_with(c.section), "bad.yaml");
      sensing_from_scene(s);
      ADD_FAILURE() << "accepted: " << c.section;
    } catch (const InputError& e) {
      const std::string what = e.what();
      EXPECT_EQ(what.rfind(c.expected, 0), 0u) << what;
      EXPECT_EQ(what.find('\n'), std::string::npos) << what;
    }
  }
}

}  // namespace
}  // namespace nullspace
