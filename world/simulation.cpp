#include "nullspace/world/simulation.hpp"

#include <BulletCollision/NarrowPhaseCollision/btGjkEpaPenetrationDepthSolver.h>
#include <BulletCollision/NarrowPhaseCollision/btGjkPairDetector.h>
#include <BulletCollision/NarrowPhaseCollision/btPointCollector.h>
#include <BulletCollision/NarrowPhaseCollision/btVoronoiSimplexSolver.h>
#include <BulletDynamics/Featherstone/btMultiBodyConstraintSolver.h>

#include <octomap/OcTree.h>
#include <algorithm>
#include <array>
#include <map>
#include <random>

#include "nullspace/models/dynamics.hpp"
#include "nullspace/world/bullet_robot.hpp"
#include "nullspace/world/collision_checker.hpp"
#include "nullspace/world/collision_space.hpp"
#include "nullspace/world/depth_sensor.hpp"

namespace nullspace {

namespace {

using detail::from_bt;
using detail::to_bt;

// A convex piece for distance queries: a robot collision shape or an obstacle element.
struct Piece {
  btConvexShape* shape = nullptr;
  btTransform local;     // in the link frame (robot) or the obstacle frame (obstacle)
  double bound = 0.0;    // bounding-sphere radius about local's origin
  int owner = -1;        // robot body, or obstacle index
  int model_shape = -1;  // robot: RobotModel collision shape index
  btTransform world;     // updated before queries
  // Robot capsules: half the distance between the sphere centres and the radius (for the
  // segment lower bound); other shapes: 0 and the bounding radius.
  double half_length = 0.0;
  double radius = 0.0;
  btVector3 seg_a = btVector3(0, 0, 0),
            seg_b = btVector3(
                0, 0, 0);  // world: the capsule's segment (a point for other shapes), updated with world
  // Robot mesh hulls: their sphere cover, entries of the simulation's cover arrays.
  int cover_first = 0, cover_count = 0;
};

// The dynamics world without the multibody's predicted transforms: Bullet predicts the
// links' next poses into their colliders' interpolation transforms, which only continuous
// collision detection of rigid bodies and deformables would read, and this world has neither
// (the obstacles are static or kinematic; the robot steps with its integrated transforms).
struct World : btMultiBodyDynamicsWorld {
  using btMultiBodyDynamicsWorld::btMultiBodyDynamicsWorld;
  void predictUnconstraintMotion(btScalar dt) override {
    btDiscreteDynamicsWorld::predictUnconstraintMotion(dt);
  }
};

struct Closest {
  double distance = 1e9;
  btVector3 p_a, p_b, normal;  // normal from b to a
};

// Bullet's pools of contact manifolds and collision algorithms, sized from the scene: at most one
// of each per pair of colliders (robot shapes against obstacles and against each other), twice
// over for headroom. Bullet's default (4096 each) costs a few milliseconds of clearing per
// simulation built (a study builds one per run); past its pool Bullet would allocate, so the
// pool holds every pair there can be.
btDefaultCollisionConstructionInfo pool_sizes(const RobotModel& model,
                                              const std::vector<Obstacle>& obstacles) {
  const std::size_t shapes = model.collision_shapes().size();
  const std::size_t pairs = shapes * (obstacles.size() + shapes);
  btDefaultCollisionConstructionInfo info;
  info.m_defaultMaxPersistentManifoldPoolSize = static_cast<int>(std::min<std::size_t>(4096, 2 * pairs + 64));
  info.m_defaultMaxCollisionAlgorithmPoolSize = info.m_defaultMaxPersistentManifoldPoolSize;
  return info;
}

}  // namespace

struct Simulation::Impl {
  const RobotModel& model;
  std::vector<Obstacle> obstacles;
  SimulationOptions options;

  btDefaultCollisionConfiguration config{pool_sizes(model, obstacles)};
  btCollisionDispatcher dispatcher{&config};
  btDbvtBroadphase broadphase;
  btMultiBodyConstraintSolver solver;
  World world{&dispatcher, &broadphase, &solver, &config};
  std::unique_ptr<detail::BulletRobot> robot;

  std::vector<std::unique_ptr<btCollisionShape>> obstacle_shapes;
  std::vector<std::unique_ptr<btRigidBody>> obstacle_bodies;
  std::vector<Piece> robot_pieces;
  std::vector<btVector3> cover_local, cover_world;  // hull pieces' cover centres: link frame, world
  std::vector<double> cover_radius;
  std::vector<Piece> obstacle_pieces;
  std::vector<std::pair<int, int>> self_pairs;  // robot piece index pairs that are checked
  mutable long dropped_pairs = 0;               // sensed pairs that did not fit the caller's buffer
  mutable btVoronoiSimplexSolver simplex;
  mutable btGjkEpaPenetrationDepthSolver epa;

  double t = 0.0;
  RobotState state;
  Eigen::VectorXd command;
  Eigen::VectorXd tau;
  Eigen::VectorXd dqd;  // velocity mode: (q̇_cmd − q̇)/dt
  // Velocity mode, saturated drives (drive_torques): the non-inertial torque c, the joints at
  // their effort (±1, 0 free), and the saturated block's system, all sized once.
  Eigen::VectorXd drive_c, drive_rhs, drive_qdd;
  Eigen::VectorXi drive_sat;
  Eigen::MatrixXd drive_A;
  RobotData data;
  GroundTruth truth;
  std::vector<Closest> scratch;  // per (body, obstacle)
  struct Candidate {
    double lb;
    int a, b;
  };
  std::vector<Candidate> order;  // robot × obstacle pieces, sized once

  // Temporal coherence of the ground-truth queries. Per (robot piece, obstacle piece) pair,
  // index ia * obstacle_pieces.size() + ib: a carried bound C such that the true distance is at
  // least C − kCarryTol (the tolerance covers GJK's own error), or kNoBound. Between two
  // updates no point of a piece moves farther than its motion bound (origin displacement plus
  // ‖ΔR‖_F times its bounding radius), so a pair that was at least C − kCarryTol > 0 apart is
  // now at least C − kCarryTol − (motion_a + motion_b) apart. Invalid after reset().
  static constexpr double kCarryTol = 1e-4;  // m
  static constexpr double kNoBound = -1e300;
  std::vector<double> carried;
  std::vector<btTransform> robot_prev, obstacle_prev;  // piece world transforms at the last update
  std::vector<double> robot_motion, obstacle_motion;
  bool coherent = false;                   // the previous update's transforms and bounds apply
  int min_piece_a = -1, min_piece_b = -1;  // the closest pair at the last update

  // Octomap sensing (null in exact mode): the depth sensor, when its next scan is due
  // (scan_t0 + scan_k / rate), and the per-body scratch of sense().
  std::unique_ptr<detail::DepthSensor> sensor;
  double scan_t0 = 0.0;
  long scan_k = 0;
  mutable std::vector<ProximityPair> perceived;  // octomap sensing: per body and obstacle
  mutable std::vector<int> perceived_found;      // a shape's obstacles found so far

  // The joint drives' inner loop in velocity mode: the torque that reaches the commanded
  // velocity in one step, τ = H q̈* + c with q̈* = (q̇_cmd − q̇)/dt and c = h + g + d q̇, within
  // each joint's effort:
  //  1. where that needs more than some joint's effort, the loop accelerates along q̈* as fast
  //     as the efforts allow, q̈ = κ q̈* with the largest κ ∈ [0, 1] that keeps every joint whose
  //     c_i alone is within its effort there (the joints stay coordinated; saturating τ_i alone
  //     would leave the other joints' torques computed for an acceleration the saturated joint
  //     does not make, and the coupling of H would fling them);
  //  2. a joint that still exceeds its effort (c_i alone beyond it: gravity it cannot hold) gets
  //     exactly ±effort and moves as the dynamics make it, the others keep q̈_F = κ q̈*_F: with
  //     S the saturated joints and F the free ones,
  //       H_SS q̈_S = τ_S − c_S − H_SF q̈_F,   τ_F = H_FF q̈_F + H_FS q̈_S + c_F,
  //     repeated while a free joint's torque leaves its effort (at most n passes).
  // No allocation.
  void drive_torques() {
    const int n = model.dof();
    const Eigen::MatrixXd& H = mass_matrix(model, data, state.q);
    dqd = (command - state.qd) / options.dt;
    drive_c = bias_torque(model, data, state.q, state.qd);
    if (options.gravity) drive_c += gravity_torque(model, data, state.q);
    for (int i = 0; i < n; ++i) drive_c[i] += model.joints()[i].damping * state.qd[i];
    drive_qdd.noalias() = H * dqd;  // the torque of q̈*, scratch
    double kappa = 1.0;
    for (int i = 0; i < n; ++i) {
      const double effort = model.joints()[i].effort;
      const double t1 = drive_qdd[i];
      if (std::abs(drive_c[i]) >= effort || std::abs(drive_c[i] + t1) <= effort) continue;
      kappa = std::min(kappa, (std::copysign(effort, t1) - drive_c[i]) / t1);
    }
    dqd *= std::clamp(kappa, 0.0, 1.0);
    drive_sat.setZero();
    drive_qdd = dqd;
    for (int pass = 0; pass <= n; ++pass) {
      tau.noalias() = H * drive_qdd;
      tau += drive_c;
      bool added = false;
      for (int i = 0; i < n; ++i) {
        const double effort = model.joints()[i].effort;
        if (drive_sat[i] == 0 && std::abs(tau[i]) > effort) {
          drive_sat[i] = tau[i] > 0.0 ? 1 : -1;
          added = true;
        }
      }
      if (!added) break;
      // The saturated joints' accelerations: gather H_SS and its right side, solve by Cholesky
      // in place (H is symmetric positive definite, so is every principal block).
      int k = 0;
      for (int i = 0; i < n; ++i) {
        if (drive_sat[i] == 0) continue;
        double r = drive_sat[i] * model.joints()[i].effort - drive_c[i];
        int kk = 0;
        for (int j = 0; j < n; ++j) {
          if (drive_sat[j] == 0) {
            r -= H(i, j) * dqd[j];
          } else {
            drive_A(k, kk++) = H(i, j);
          }
        }
        drive_rhs[k++] = r;
      }
      for (int a = 0; a < k; ++a) {  // A = L Lᵀ, L in the lower triangle
        for (int b = 0; b <= a; ++b) {
          double v = drive_A(a, b);
          for (int c = 0; c < b; ++c) v -= drive_A(a, c) * drive_A(b, c);
          drive_A(a, b) = a == b ? std::sqrt(std::max(v, 1e-300)) : v / drive_A(b, b);
        }
      }
      for (int a = 0; a < k; ++a) {  // L y = r
        for (int c = 0; c < a; ++c) drive_rhs[a] -= drive_A(a, c) * drive_rhs[c];
        drive_rhs[a] /= drive_A(a, a);
      }
      for (int a = k - 1; a >= 0; --a) {  // Lᵀ x = y
        for (int c = a + 1; c < k; ++c) drive_rhs[a] -= drive_A(c, a) * drive_rhs[c];
        drive_rhs[a] /= drive_A(a, a);
      }
      for (int i = 0, a = 0; i < n; ++i) drive_qdd[i] = drive_sat[i] == 0 ? dqd[i] : drive_rhs[a++];
    }
    for (int i = 0; i < n; ++i) {
      const double effort = model.joints()[i].effort;
      tau[i] = std::clamp(tau[i], -effort, effort);
    }
  }

  Impl(const RobotModel& m, std::vector<Obstacle> obs, const SimulationOptions& opt)
      : model(m), obstacles(std::move(obs)), options(opt), data(m) {
    world.setGravity(options.gravity ? to_bt(model.gravity()) : btVector3(0, 0, 0));
    world.getSolverInfo().m_numIterations = options.solver_iterations;
    // Bullet refreshes the AABBs of active objects only: the robot's colliders and the moving
    // (kinematic, never deactivated) obstacles. Static obstacles never move, their AABBs stay
    // as computed when they were added.
    world.setForceUpdateAllAabbs(false);
    robot = std::make_unique<detail::BulletRobot>(model, world);
    robot->enable_limits(options.joint_limits);
    build_obstacles();
    build_robot_pieces();
    cover_world.assign(cover_local.size(), btVector3(0, 0, 0));
    const int n = model.dof();
    state.q = Eigen::VectorXd::Zero(n);
    state.qd = Eigen::VectorXd::Zero(n);
    command = Eigen::VectorXd::Zero(n);
    tau = Eigen::VectorXd::Zero(n);
    dqd = Eigen::VectorXd::Zero(n);
    drive_c = Eigen::VectorXd::Zero(n);
    drive_rhs = Eigen::VectorXd::Zero(n);
    drive_qdd = Eigen::VectorXd::Zero(n);
    drive_sat = Eigen::VectorXi::Zero(n);
    drive_A = Eigen::MatrixXd::Zero(n, n);
    truth.distance.assign(static_cast<std::size_t>(model.num_bodies()) * obstacles.size(), 1e9);
    scratch.resize(truth.distance.size());
    order.reserve(robot_pieces.size() * obstacle_pieces.size());
    carried.assign(robot_pieces.size() * obstacle_pieces.size(), kNoBound);
    robot_prev.resize(robot_pieces.size());
    obstacle_prev.resize(obstacle_pieces.size());
    robot_motion.assign(robot_pieces.size(), 0.0);
    obstacle_motion.assign(obstacle_pieces.size(), 0.0);
    build_self_pairs();
    // At most one contact per checked piece pair: the list never has to drop one.
    truth.contacts.reserve(robot_pieces.size() * obstacle_pieces.size() + self_pairs.size());
    if (options.sensing.mode == SensingMode::Octomap) {
      // The perceived distance field (perceived_field(), computed when read) reaches every
      // piece's bounding sphere plus the influence distance and its own quantization.
      double max_bound = 0.0;
      for (const Piece& p : robot_pieces) max_bound = std::max(max_bound, p.bound);
      const double v = options.sensing.voxel;
      const double max_distance = options.influence_distance + max_bound + 2.0 * 0.8660254037844386 * v + v;
      sensor = std::make_unique<detail::DepthSensor>(options.sensing, max_distance,
                                                     static_cast<int>(obstacles.size()), detail::kRobotGroup,
                                                     detail::kObstacleGroup);
      perceived.resize(static_cast<std::size_t>(model.num_bodies()) * obstacles.size());
      perceived_found.resize(obstacles.size());
    }
  }

  ~Impl() {
    for (auto& b : obstacle_bodies) world.removeRigidBody(b.get());
    robot.reset();
  }

  btCollisionShape* keep(std::unique_ptr<btCollisionShape> s) {
    obstacle_shapes.push_back(std::move(s));
    return obstacle_shapes.back().get();
  }

  // Occupied voxels of a voxel source as boxes in the obstacle frame, merged along x.
  std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> voxel_boxes(const Obstacle& o) const {
    std::vector<std::pair<Eigen::Vector3d, double>> cubes;  // centre, half edge
    if (o.shape == ObstacleShape::Octomap && o.octree) {
      for (auto it = o.octree->begin_leafs(); it != o.octree->end_leafs(); ++it) {
        if (!o.octree->isNodeOccupied(*it)) continue;
        const octomap::point3d c = it.getCoordinate();
        cubes.emplace_back(Eigen::Vector3d(c.x(), c.y(), c.z()), 0.5 * it.getSize());
      }
    } else if (o.shape == ObstacleShape::Points && o.points) {
      const double r = options.voxel_size;
      std::map<std::tuple<long, long, long>, bool> seen;
      for (const Eigen::Vector3d& p : *o.points) {
        const auto key =
            std::make_tuple(std::lround(std::floor(p.x() / r)), std::lround(std::floor(p.y() / r)),
                            std::lround(std::floor(p.z() / r)));
        if (seen.emplace(key, true).second) {
          cubes.emplace_back(Eigen::Vector3d((std::get<0>(key) + 0.5) * r, (std::get<1>(key) + 0.5) * r,
                                             (std::get<2>(key) + 0.5) * r),
                             0.5 * r);
        }
      }
    }
    // Merge runs of equal cubes that touch along x (same y, z and size).
    std::sort(cubes.begin(), cubes.end(), [](const auto& a, const auto& b) {
      return std::make_tuple(a.second, a.first.z(), a.first.y(), a.first.x()) <
             std::make_tuple(b.second, b.first.z(), b.first.y(), b.first.x());
    });
    std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> boxes;
    for (std::size_t i = 0; i < cubes.size();) {
      std::size_t j = i + 1;
      const double h = cubes[i].second;
      while (j < cubes.size() && cubes[j].second == h &&
             std::abs(cubes[j].first.y() - cubes[i].first.y()) < 1e-9 &&
             std::abs(cubes[j].first.z() - cubes[i].first.z()) < 1e-9 &&
             std::abs(cubes[j].first.x() - cubes[j - 1].first.x() - 2 * h) < 1e-9 * std::max(1.0, h)) {
        ++j;
      }
      const double x0 = cubes[i].first.x() - h;
      const double x1 = cubes[j - 1].first.x() + h;
      boxes.emplace_back(Eigen::Vector3d(0.5 * (x0 + x1), cubes[i].first.y(), cubes[i].first.z()),
                         Eigen::Vector3d(0.5 * (x1 - x0), h, h));
      i = j;
    }
    return boxes;
  }

  void build_obstacles() {
    for (int i = 0; i < static_cast<int>(obstacles.size()); ++i) {
      const Obstacle& o = obstacles[i];
      auto add_piece = [&](btCollisionShape* s, const btTransform& local, double bound) {
        obstacle_pieces.push_back(
            Piece{static_cast<btConvexShape*>(s), local, bound, i, -1, btTransform::getIdentity()});
      };
      btCollisionShape* shape = nullptr;
      switch (o.shape) {
        case ObstacleShape::Box: {
          const Eigen::Vector3d h = 0.5 * o.size;
          shape = keep(std::make_unique<btBoxShape>(to_bt(h)));
          shape->setMargin(0.0);
          add_piece(shape, btTransform::getIdentity(), h.norm());
          break;
        }
        case ObstacleShape::Sphere:
          shape = keep(std::make_unique<btSphereShape>(o.radius));
          add_piece(shape, btTransform::getIdentity(), o.radius);
          break;
        case ObstacleShape::Cylinder:
          shape = keep(std::make_unique<btCylinderShapeZ>(btVector3(o.radius, o.radius, 0.5 * o.length)));
          shape->setMargin(0.0);
          add_piece(shape, btTransform::getIdentity(), std::hypot(o.radius, 0.5 * o.length));
          break;
        case ObstacleShape::Capsule:
          shape = keep(std::make_unique<btCapsuleShapeZ>(o.radius, o.length));
          add_piece(shape, btTransform::getIdentity(), o.radius + 0.5 * o.length);
          break;
        case ObstacleShape::Octomap:
        case ObstacleShape::Points: {
          const auto boxes = voxel_boxes(o);
          auto compound = std::make_unique<btCompoundShape>(true, static_cast<int>(boxes.size()));
          for (const auto& [c, h] : boxes) {
            btCollisionShape* box = keep(std::make_unique<btBoxShape>(to_bt(h)));
            box->setMargin(0.0);
            const btTransform local(btMatrix3x3::getIdentity(), to_bt(c));
            compound->addChildShape(local, box);
            add_piece(box, local, h.norm());
          }
          shape = keep(std::move(compound));
          break;
        }
      }
      btRigidBody::btRigidBodyConstructionInfo info(0.0, nullptr, shape);
      info.m_startWorldTransform = to_bt(o.pose_at(0.0));
      info.m_friction = 0.5;
      auto body = std::make_unique<btRigidBody>(info);
      body->setUserIndex(i);  // the depth sensor names what its rays hit
      if (o.moving()) {
        body->setCollisionFlags(body->getCollisionFlags() | btCollisionObject::CF_KINEMATIC_OBJECT);
        body->setActivationState(DISABLE_DEACTIVATION);
      }
      world.addRigidBody(body.get(), detail::kObstacleGroup, detail::kRobotGroup);
      obstacle_bodies.push_back(std::move(body));
    }
  }

  void build_robot_pieces() {
    for (int b = 0; b < model.num_bodies(); ++b) {
      btMultiBodyLinkCollider* col = robot->collider(b);
      if (col == nullptr) continue;
      auto* compound = static_cast<btCompoundShape*>(col->getCollisionShape());
      const auto& ids = robot->collider_shapes(b);
      for (int k = 0; k < compound->getNumChildShapes(); ++k) {
        const CollisionShape& cs = model.collision_shapes()[ids[k]];
        const double bound = bounding_radius(cs);
        robot_pieces.push_back(Piece{static_cast<btConvexShape*>(compound->getChildShape(k)),
                                     compound->getChildTransform(k), bound, b, ids[k],
                                     btTransform::getIdentity()});
        Piece& p = robot_pieces.back();
        p.radius = bound;
        if (cs.type == CollisionShape::Type::Capsule) {
          p.half_length = 0.5 * cs.length;
          p.radius = cs.radius;
        }
        if (cs.type == CollisionShape::Type::Hull) {
          p.cover_first = static_cast<int>(cover_local.size());
          p.cover_count = static_cast<int>(cs.hull->spheres.size());
          for (const Eigen::Vector4d& ball : cs.hull->spheres) {
            cover_local.push_back(to_bt(Eigen::Vector3d(ball.head<3>())));
            cover_radius.push_back(ball[3]);
          }
        }
      }
    }
  }

  void update_piece_transforms() {
    for (Piece& p : robot_pieces) {
      p.world = robot->collider(p.owner)->getWorldTransform() * p.local;
      const btVector3 h = p.world.getBasis().getColumn(2) * p.half_length;
      p.seg_a = p.world.getOrigin() - h;
      p.seg_b = p.world.getOrigin() + h;
      for (int i = p.cover_first; i < p.cover_first + p.cover_count; ++i)
        cover_world[i] = p.world * cover_local[i];
    }
    for (Piece& p : obstacle_pieces) p.world = obstacle_bodies[p.owner]->getWorldTransform() * p.local;
  }

  Closest closest(const Piece& a, const Piece& b) const {
    btGjkPairDetector gjk(a.shape, b.shape, &simplex, &epa);
    btGjkPairDetector::ClosestPointInput in;
    in.m_transformA = a.world;
    in.m_transformB = b.world;
    btPointCollector out;
    gjk.getClosestPoints(in, out, nullptr);
    Closest c;
    if (!out.m_hasResult) return c;
    c.distance = out.m_distance;
    c.p_b = out.m_pointInWorld;
    c.normal = out.m_normalOnBInWorld;
    c.p_a = c.p_b + c.normal * c.distance;
    return c;
  }

  // The distance between a robot hull piece a's cover (which contains the hull) and piece b (its
  // cover too if it has one, else its bounding sphere); +inf when a has no cover. Where positive
  // it is a lower bound of the pieces' distance (the covers are apart, so are the hulls); a
  // negative value means only "they may touch" (a union of balls is not convex, so it does not
  // bound a penetration depth). Every use below acts on positive values only.
  double cover_lower_bound(const Piece& a, const Piece& b) const {
    double lb = std::numeric_limits<double>::infinity();
    for (int i = a.cover_first; i < a.cover_first + a.cover_count; ++i) {
      if (b.cover_count == 0) {
        lb = std::min(lb, (cover_world[i] - b.world.getOrigin()).length() - cover_radius[i] - b.bound);
        continue;
      }
      for (int j = b.cover_first; j < b.cover_first + b.cover_count; ++j) {
        lb = std::min(lb, (cover_world[i] - cover_world[j]).length() - cover_radius[i] - cover_radius[j]);
      }
    }
    return lb;
  }

  static double lower_bound(const Piece& a, const Piece& b) {
    return (a.world.getOrigin() - b.world.getOrigin()).length() - a.bound - b.bound;
  }

  // A tighter lower bound for a robot piece a: the distance from b's bounding sphere to a's
  // segment (a capsule's axis; the centre of other shapes), less a's radius.
  static double segment_lower_bound(const Piece& a, const Piece& b) {
    const btVector3 ab = a.seg_b - a.seg_a;
    const btVector3 ac = b.world.getOrigin() - a.seg_a;
    const double len2 = ab.length2();
    const double t = len2 > 0.0 ? std::clamp(ac.dot(ab) / len2, 0.0, 1.0) : 0.0;
    return (ac - t * ab).length() - a.radius - b.bound;
  }

  // Self pairs: the pieces of the body pairs the collision checker checks (not parent and
  // child, not ignored by the scene or its SRDF, not in contact at the reference configuration):
  // one rule for the planner, the controller's proximity and the simulation's contacts.
  void build_self_pairs() {
    if (!options.self_collision) return;
    const CollisionSpace empty(SceneWorld{}, CollisionSpace::Options{});
    CollisionCheckerOptions co;
    co.ignore = options.self_ignore;
    const CollisionChecker checker(model, empty, co);
    const std::vector<std::pair<int, int>>& bodies = checker.self_pairs();  // sorted, a < b
    for (int i = 0; i < static_cast<int>(robot_pieces.size()); ++i) {
      for (int j = i + 1; j < static_cast<int>(robot_pieces.size()); ++j) {
        const int a = robot_pieces[i].owner, b = robot_pieces[j].owner;
        if (std::binary_search(bodies.begin(), bodies.end(), std::make_pair(std::min(a, b), std::max(a, b))))
          self_pairs.emplace_back(i, j);
      }
    }
  }

  void place_obstacles() {
    for (std::size_t i = 0; i < obstacles.size(); ++i) {
      if (!obstacles[i].moving()) continue;
      const btTransform X = to_bt(obstacles[i].pose_at(t));
      btRigidBody& body = *obstacle_bodies[i];
      const btVector3 velocity = (X.getOrigin() - body.getWorldTransform().getOrigin()) / options.dt;
      body.setWorldTransform(X);
      body.setInterpolationWorldTransform(X);
      body.setLinearVelocity(velocity);
      body.setInterpolationLinearVelocity(velocity);
    }
  }

  void scan() {
    for (auto& b : obstacle_bodies) world.updateSingleAabb(b.get());
    sensor->scan(world);
  }

  // After a step: a scan when the clock has reached the next scan time.
  void maybe_scan() {
    const double period = 1.0 / options.sensing.rate_hz;
    const double next = scan_t0 + static_cast<double>(scan_k) * period;
    if (t < next - 1e-9 * std::max(1.0, std::abs(next))) return;
    scan();
    while (scan_t0 + static_cast<double>(scan_k) * period <= t + 1e-9 * std::max(1.0, std::abs(t))) ++scan_k;
  }

  // Octomap sensing: per body and obstacle, the closest occupied voxel cube of the perceived
  // map that the rays attributed to that obstacle, exact (VoxelGrid::voxel_distance over the
  // occupied voxels, which skips empty space by blocks; each shape asks for its nearest voxel,
  // then for the nearest of another obstacle, until none is within the influence distance).
  // The distance field is not needed for it. A hull is measured from its sphere cover, after a
  // test of the ball that holds the cover.
  void sense_perceived(std::vector<ProximityPair>& out) const {
    out.clear();
    const VoxelGrid& grid = sensor->occupied();
    if (grid.count() == 0) return;
    const double influence = options.influence_distance;
    const std::size_t nobs = obstacles.size();
    for (ProximityPair& p : perceived) p.distance = 1e9;
    for (const Piece& a : robot_pieces) {
      // The root body cannot move: its pairs give the controller nothing to do, and the floor or
      // table it stands on would read up to √3·v closer than it is (a protective stop at rest).
      if (a.owner == 0) continue;
      const Eigen::Vector3d centre = from_bt(a.world.getOrigin());
      const CollisionShape& cs = model.collision_shapes()[a.model_shape];
      // One shape's distances to the voxels of each obstacle into the piece's pairs.
      auto consider = [&](const ConvexShape& shape) {
        int found = 0;
        while (found < static_cast<int>(nobs)) {
          int obstacle = -1;
          Eigen::Vector3d p_shape, p_voxel;
          const double d = grid.voxel_distance(shape, influence, obstacle, &p_shape, &p_voxel, nullptr,
                                               perceived_found.data(), found);
          if (obstacle < 0 || obstacle >= static_cast<int>(nobs)) return;
          perceived_found[static_cast<std::size_t>(found++)] = obstacle;
          ProximityPair& p =
              perceived[static_cast<std::size_t>(a.owner) * nobs + static_cast<std::size_t>(obstacle)];
          if (d >= p.distance) continue;
          p.body = a.owner;
          p.shape = a.model_shape;
          p.obstacle = obstacle;
          p.p_robot = p_shape;
          p.p_obstacle = p_voxel;
          p.distance = d;
          // voxel_distance's points satisfy p_shape − p_voxel = d·n with n the unit normal.
          const Eigen::Vector3d w = p_shape - p_voxel;
          if (std::abs(d) > 1e-12 && w.norm() > 1e-12) {
            p.normal = w / d;
          } else {
            const Eigen::Vector3d u = shape.X_WS.p - p_voxel;
            p.normal = u.norm() > 1e-12 ? Eigen::Vector3d(u / u.norm()) : Eigen::Vector3d::UnitZ();
          }
        }
      };
      switch (cs.type) {
        case CollisionShape::Type::Capsule:
          consider(ConvexShape::capsule(from_bt(a.world), cs.radius, 0.5 * cs.length));
          break;
        case CollisionShape::Type::Sphere:
          consider(ConvexShape::sphere(centre, cs.radius));
          break;
        case CollisionShape::Type::Box:
          consider(ConvexShape::sphere(centre, a.bound));  // its bounding sphere: closer, never farther
          break;
        case CollisionShape::Type::Hull: {
          // The ball about the hull frame's origin that holds its whole cover (the cover's
          // spheres reach beyond the hull's own bounding sphere).
          double reach = 0.0;
          for (const Eigen::Vector4d& ball : cs.hull->spheres)
            reach = std::max(reach, ball.head<3>().norm() + ball[3]);
          int none = -1;
          grid.voxel_distance(ConvexShape::sphere(centre, reach), influence, none);
          if (none < 0) break;                   // nothing within the influence distance of its cover
          const Transform X = from_bt(a.world);  // the hull frame
          for (const Eigen::Vector4d& ball : cs.hull->spheres) {  // its cover: closer, never farther
            const Eigen::Vector3d c = X * Eigen::Vector3d(ball.head<3>());
            consider(ConvexShape::sphere(c, ball[3]));
          }
          break;
        }
      }
    }
    for (const ProximityPair& p : perceived) {
      if (p.distance >= influence) continue;
      if (out.size() == out.capacity()) {
        ++dropped_pairs;
        continue;
      }
      out.push_back(p);
    }
  }

  // How far any point of a piece within `radius` of its frame origin moved from `from` to `to`
  // (at most): the origin's displacement plus ‖R_to − R_from‖_F · radius.
  static double motion(const btTransform& from, const btTransform& to, double radius) {
    double r2 = 0.0;
    for (int i = 0; i < 3; ++i) r2 += (to.getBasis()[i] - from.getBasis()[i]).length2();
    return (to.getOrigin() - from.getOrigin()).length() + std::sqrt(r2) * radius;
  }

  // The carried bound of a pair after an exact query (kNoBound unless clearly separated).
  static double carried_from(double d) { return d > kCarryTol && d < 1e9 ? d : kNoBound; }

  void update_truth() {
    update_piece_transforms();
    truth.contacts.clear();
    const int nobs = static_cast<int>(obstacles.size());
    const int nop = static_cast<int>(obstacle_pieces.size());
    const double influence = std::max(options.influence_distance, 1e-9);  // > 0: the bounds below rely on it
    if (coherent) {
      for (std::size_t i = 0; i < robot_pieces.size(); ++i) {
        robot_motion[i] = motion(robot_prev[i], robot_pieces[i].world, robot_pieces[i].bound);
      }
      for (std::size_t i = 0; i < obstacle_pieces.size(); ++i) {
        obstacle_motion[i] = motion(obstacle_prev[i], obstacle_pieces[i].world, obstacle_pieces[i].bound);
      }
    } else {
      std::fill(carried.begin(), carried.end(), kNoBound);
      min_piece_a = min_piece_b = -1;
    }
    for (std::size_t i = 0; i < robot_pieces.size(); ++i) robot_prev[i] = robot_pieces[i].world;
    for (std::size_t i = 0; i < obstacle_pieces.size(); ++i) obstacle_prev[i] = obstacle_pieces[i].world;
    coherent = true;
    for (Closest& c : scratch) c.distance = 1e9;
    std::fill(truth.distance.begin(), truth.distance.end(), 1e9);
    // Exact distances for every pair that may come closer than the influence distance (the
    // sensor needs those); lower bounds for the others. A pair is skipped when a lower bound —
    // bounding spheres, the capsule segment, or the bound carried from the last update —
    // reaches the influence distance; the carried bound counts only with a tolerance above
    // GJK's error, so every pair skipped here would have given a distance at or beyond it.
    double best = 1e9;  // smallest exact distance so far
    int best_body = -1, best_obstacle = -1;
    std::array<btVector3, 2> best_points = {btVector3(0, 0, 0), btVector3(0, 0, 0)};
    order.clear();  // pairs not computed exactly for the influence distance, by lower bound
    for (int ia = 0; ia < static_cast<int>(robot_pieces.size()); ++ia) {
      const Piece& a = robot_pieces[ia];
      const double ma = robot_motion[ia];
      const std::size_t row = static_cast<std::size_t>(a.owner) * nobs;
      double* const carry_row = carried.data() + static_cast<std::size_t>(ia) * nop;
      for (int ib = 0; ib < nop; ++ib) {
        const Piece& b = obstacle_pieces[ib];
        const std::size_t k = row + b.owner;
        double& C = carry_row[ib];
        if (C != kNoBound) {
          C -= ma + obstacle_motion[ib];
          if (C - kCarryTol <= 0.0) C = kNoBound;
        }
        const double carried_lb = C - kCarryTol;
        if (carried_lb >= influence) {
          truth.distance[k] = std::min(truth.distance[k], carried_lb);
          order.push_back({carried_lb, ia, ib});
          continue;
        }
        const double lb = lower_bound(a, b);
        if (lb > 0.0) C = std::max(C, lb + kCarryTol);
        if (lb >= influence) {
          truth.distance[k] = std::min(truth.distance[k], lb);
          order.push_back({lb, ia, ib});
          continue;
        }
        // Pairs provably beyond the influence distance need no closest points: the sensor
        // does not report them, they are no contacts, and the overall minimum below visits
        // them if one could be the closest.
        const double slb =
            a.cover_count > 0 ? std::max(lb, cover_lower_bound(a, b)) : segment_lower_bound(a, b);
        if (slb > 0.0) C = std::max(C, slb + kCarryTol);
        const double key = std::max(slb, C - kCarryTol);
        if (key >= influence) {
          truth.distance[k] = std::min(truth.distance[k], key);
          order.push_back({key, ia, ib});
          continue;
        }
        // Not the closest pair of its body and obstacle.
        if (lb >= scratch[k].distance || carried_lb >= scratch[k].distance) continue;
        const Closest c = closest(a, b);
        C = carried_from(c.distance);
        if (c.distance < scratch[k].distance) scratch[k] = c;
        if (c.distance < best) {
          best = c.distance;
          best_body = a.owner;
          best_obstacle = b.owner;
          best_points = {c.p_a, c.p_b};
          min_piece_a = ia;
          min_piece_b = ib;
        }
        if (c.distance < 0.0 && truth.contacts.size() < truth.contacts.capacity()) {
          truth.contacts.push_back(Contact{a.owner, b.owner, -1, -c.distance, from_bt(c.p_a)});
        }
      }
    }
    for (std::size_t k = 0; k < scratch.size(); ++k) {
      if (scratch[k].distance < 1e9) truth.distance[k] = std::min(truth.distance[k], scratch[k].distance);
    }
    // The overall minimum is exact: if a skipped pair could be closer than the best exact
    // distance, visit such pairs by increasing lower bound until the bound reaches it — the
    // last update's closest pair first, as it most likely still is.
    auto visit = [&](const Candidate& o) {
      const Closest c = closest(robot_pieces[o.a], obstacle_pieces[o.b]);
      const double d = c.distance;
      carried[static_cast<std::size_t>(o.a) * nop + o.b] = carried_from(d);
      if (d < best) {
        best = d;
        best_body = robot_pieces[o.a].owner;
        best_obstacle = obstacle_pieces[o.b].owner;
        best_points = {c.p_a, c.p_b};
        min_piece_a = o.a;
        min_piece_b = o.b;
      }
    };
    auto open = std::partition(order.begin(), order.end(), [&](const Candidate& o) { return o.lb < best; });
    if (open != order.begin()) {
      const int seed_a = min_piece_a, seed_b = min_piece_b;
      for (auto it = order.begin(); it != open; ++it) {
        if (it->a == seed_a && it->b == seed_b) {
          visit(*it);
          std::iter_swap(it, open - 1);
          --open;
          break;
        }
      }
      open = std::partition(order.begin(), open, [&](const Candidate& o) { return o.lb < best; });
      std::sort(order.begin(), open, [](const auto& x, const auto& y) { return x.lb < y.lb; });
      for (auto it = order.begin(); it != open; ++it) {
        if (it->lb >= best) break;
        visit(*it);
      }
    }
    truth.min_distance = best;
    truth.min_body = best_body;
    truth.min_obstacle = best_obstacle;
    truth.min_point_robot = from_bt(best_points[0]);
    truth.min_point_obstacle = from_bt(best_points[1]);
    for (const auto& [i, j] : self_pairs) {
      const Piece& a = robot_pieces[i];
      const Piece& b = robot_pieces[j];
      if (lower_bound(a, b) >= 0.0) continue;
      if (a.cover_count > 0 ? cover_lower_bound(a, b) >= 0.0
                            : b.cover_count > 0 && cover_lower_bound(b, a) >= 0.0)
        continue;
      const Closest c = closest(a, b);
      if (c.distance < 0.0 && truth.contacts.size() < truth.contacts.capacity()) {
        truth.contacts.push_back(Contact{a.owner, -1, b.owner, -c.distance, from_bt(c.p_a)});
      }
    }
  }
};

Simulation::Simulation(const RobotModel& model, std::vector<Obstacle> obstacles,
                       const SimulationOptions& options)
    : impl_(std::make_unique<Impl>(model, std::move(obstacles), options)) {
  reset(impl_->state.q, impl_->state.qd, 0.0);
}

Simulation::~Simulation() = default;

const RobotModel& Simulation::model() const {
  return impl_->model;
}
const std::vector<Obstacle>& Simulation::obstacles() const {
  return impl_->obstacles;
}
const SimulationOptions& Simulation::options() const {
  return impl_->options;
}
double Simulation::time() const {
  return impl_->t;
}
const RobotState& Simulation::state() const {
  return impl_->state;
}
const GroundTruth& Simulation::ground_truth() const {
  return impl_->truth;
}
Transform Simulation::obstacle_pose(int i) const {
  return from_bt(impl_->obstacle_bodies[i]->getWorldTransform());
}

void Simulation::reset(const Eigen::VectorXd& q, const Eigen::VectorXd& qd, double t) {
  Impl& m = *impl_;
  m.t = t;
  m.state.t = t;
  m.state.q = q;
  m.state.qd = qd;
  m.robot->set_state(q, qd);
  for (std::size_t i = 0; i < m.obstacles.size(); ++i) {
    const btTransform X = to_bt(m.obstacles[i].pose_at(t));
    m.obstacle_bodies[i]->setWorldTransform(X);
    m.obstacle_bodies[i]->setInterpolationWorldTransform(X);
  }
  m.command.setZero();
  m.coherent = false;  // the state jumped: no bounds carry over
  m.update_truth();
  if (m.sensor) {
    m.sensor->clear();
    m.scan_t0 = t;
    m.scan_k = 0;
    m.maybe_scan();
  }
}

void Simulation::set_command(const Eigen::VectorXd& command) {
  Impl& m = *impl_;
  m.command = command;
}

void Simulation::step() {
  Impl& m = *impl_;
  m.t += m.options.dt;
  m.place_obstacles();
  btMultiBody& body = m.robot->multibody();
  const int n = m.model.dof();
  if (m.options.mode == CommandMode::Velocity) {
    m.drive_torques();
  } else {
    m.tau = m.command;
  }
  for (int i = 0; i < n; ++i) {
    const double tau = m.tau[i] - m.model.joints()[i].damping * m.state.qd[i];
    if (tau != 0.0) body.addJointTorque(i, tau);
  }
  m.robot->update_active_limits(m.state.q, m.state.qd, m.options.dt);
  m.world.stepSimulation(m.options.dt, 0, m.options.dt);
  m.robot->get_state(m.state.q, m.state.qd);
  m.state.t = m.t;
  m.update_truth();
  if (m.sensor) m.maybe_scan();
}

int Simulation::max_pairs() const {
  return impl_->model.num_bodies() * static_cast<int>(impl_->obstacles.size());
}

long Simulation::dropped_pairs() const {
  return impl_->dropped_pairs;
}

int Simulation::sensor_scans() const {
  return impl_->sensor ? impl_->sensor->scans() : 0;
}

const octomap::OcTree* Simulation::perceived_octree() const {
  return impl_->sensor ? &impl_->sensor->octree() : nullptr;
}

long Simulation::perceived_voxels(int obstacle) const {
  return impl_->sensor ? impl_->sensor->voxel_count(obstacle) : 0;
}

const VoxelGrid* Simulation::perceived_grid() const {
  return impl_->sensor ? &impl_->sensor->occupied() : nullptr;
}

const DistanceField* Simulation::perceived_field() const {
  return impl_->sensor ? impl_->sensor->field() : nullptr;
}

void Simulation::sense(std::vector<ProximityPair>& out) const {
  const Impl& m = *impl_;
  if (m.sensor) {
    m.sense_perceived(out);
    return;
  }
  out.clear();
  const int nobs = static_cast<int>(m.obstacles.size());
  for (int b = 0; b < m.model.num_bodies(); ++b) {
    for (int o = 0; o < nobs; ++o) {
      const Closest& c = m.scratch[static_cast<std::size_t>(b) * nobs + o];
      if (c.distance >= m.options.influence_distance) continue;
      if (out.size() == out.capacity()) {
        ++m.dropped_pairs;
        continue;
      }
      ProximityPair p;
      p.body = b;
      p.obstacle = o;
      p.p_robot = from_bt(c.p_a);
      p.p_obstacle = from_bt(c.p_b);
      p.normal = from_bt(c.normal);
      p.distance = c.distance;
      // The exact sensor also knows how the obstacle moves (a depth sensor does not).
      if (m.obstacles[o].moving()) p.v_obstacle = m.obstacles[o].velocity_at(m.t);
      out.push_back(p);
    }
  }
}

}  // namespace nullspace
