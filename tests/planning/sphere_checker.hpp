// A simple StateChecker for the planning tests: the robot's collision shapes covered by spheres
// (exactly for spheres; capsules and boxes by conservative sphere covers), exact signed
// distances from each sphere to box, sphere, cylinder and capsule obstacles, and sphere–sphere
// self distances between bodies that are not parent and child and do not overlap at a
// reference configuration. Independent of world/'s collision space.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "nullspace/models/kinematics.hpp"
#include "nullspace/models/robot_data.hpp"
#include "nullspace/models/robot_model.hpp"
#include "nullspace/planning/state_checker.hpp"
#include "nullspace/world/obstacle.hpp"

namespace nullspace::test {

/// Signed distance from a point (world frame) to a primitive obstacle (negative inside).
inline double point_obstacle_distance(const Obstacle& o, const Eigen::Vector3d& p_W) {
  const Eigen::Vector3d p = o.X_WO.R.transpose() * (p_W - o.X_WO.p);
  switch (o.shape) {
    case ObstacleShape::Sphere:
      return p.norm() - o.radius;
    case ObstacleShape::Box: {
      const Eigen::Vector3d q = p.cwiseAbs() - 0.5 * o.size;
      return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0);
    }
    case ObstacleShape::Cylinder: {
      const Eigen::Vector2d q(p.head<2>().norm() - o.radius, std::abs(p.z()) - 0.5 * o.length);
      return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0);
    }
    case ObstacleShape::Capsule: {
      const double z = std::clamp(p.z(), -0.5 * o.length, 0.5 * o.length);
      return (p - Eigen::Vector3d(0, 0, z)).norm() - o.radius;
    }
    default:
      return std::numeric_limits<double>::infinity();  // voxel sources are not used by these tests
  }
}

class SphereChecker : public StateChecker {
 public:
  struct Sphere {
    int body;
    int frame;
    Eigen::Vector3d c_B;  // centre in the body frame
    double radius;
  };

  /// spacing (m): largest distance between neighbouring cover spheres of a capsule or box.
  SphereChecker(const RobotModel& model, std::vector<Obstacle> obstacles, double margin = 0.0,
                const Eigen::VectorXd* reference = nullptr, double spacing = 0.01)
      : model_(model), data_(model), obstacles_(std::move(obstacles)), margin_(margin) {
    for (const CollisionShape& s : model.collision_shapes()) add_cover(s, spacing);
    centres_W_.resize(spheres_.size());
    // Body bounding spheres (in body frames) for culling.
    body_centre_.assign(model.num_bodies(), Eigen::Vector3d::Zero());
    body_radius_.assign(model.num_bodies(), -1.0);
    for (int b = 0; b < model.num_bodies(); ++b) {
      Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e9), hi = Eigen::Vector3d::Constant(-1e9);
      for (const Sphere& s : spheres_) {
        if (s.body != b) continue;
        lo = lo.cwiseMin(s.c_B - Eigen::Vector3d::Constant(s.radius));
        hi = hi.cwiseMax(s.c_B + Eigen::Vector3d::Constant(s.radius));
      }
      if (lo.x() > hi.x()) continue;
      body_centre_[b] = 0.5 * (lo + hi);
      double r = 0.0;
      for (const Sphere& s : spheres_) {
        if (s.body == b) r = std::max(r, (s.c_B - body_centre_[b]).norm() + s.radius);
      }
      body_radius_[b] = r;
    }
    // Self pairs: bodies neither parent nor child of each other, apart at the reference.
    const Eigen::VectorXd q0 = reference ? *reference : Eigen::VectorXd::Zero(model.dof());
    forward_kinematics(model_, data_, q0);
    for (int a = 0; a < model.num_bodies(); ++a) {
      for (int b = a + 1; b < model.num_bodies(); ++b) {
        if (body_radius_[a] < 0 || body_radius_[b] < 0) continue;
        if (model.bodies()[b].parent == a || model.bodies()[a].parent == b) continue;
        if (body_distance(a, b) < 0.0) continue;
        self_pairs_.emplace_back(a, b);
      }
    }
  }

  int dof() const override { return model_.dof(); }
  double margin() const override { return margin_; }
  const std::vector<std::pair<int, int>>& self_pairs() const { return self_pairs_; }
  const std::vector<Obstacle>& obstacles() const { return obstacles_; }
  std::int64_t queries() const { return queries_; }

  double clearance(const Eigen::Ref<const Eigen::VectorXd>& q,
                   double cap = std::numeric_limits<double>::infinity()) override {
    ++queries_;
    update(q);
    double best = cap;
    for (const Obstacle& o : obstacles_) {
      if (!o.primitive() || !o.known) continue;
      for (int b = 0; b < model_.num_bodies(); ++b) {
        if (body_radius_[b] < 0) continue;
        const Eigen::Vector3d c = data_.X_WB[b] * body_centre_[b];
        if (point_obstacle_distance(o, c) - body_radius_[b] >= best) continue;
        for (std::size_t i = 0; i < spheres_.size(); ++i) {
          if (spheres_[i].body != b) continue;
          best = std::min(best, point_obstacle_distance(o, centres_W_[i]) - spheres_[i].radius);
        }
      }
    }
    for (const auto& [a, b] : self_pairs_) {
      const Eigen::Vector3d ca = data_.X_WB[a] * body_centre_[a], cb = data_.X_WB[b] * body_centre_[b];
      if ((ca - cb).norm() - body_radius_[a] - body_radius_[b] >= best) continue;
      best = std::min(best, body_distance(a, b));
    }
    return best;
  }

  ClosestPair closest_pair(const Eigen::Ref<const Eigen::VectorXd>& q) override {
    update(q);
    ClosestPair p;
    for (const Obstacle& o : obstacles_) {
      if (!o.primitive() || !o.known) continue;
      for (std::size_t i = 0; i < spheres_.size(); ++i) {
        const double d = point_obstacle_distance(o, centres_W_[i]) - spheres_[i].radius;
        if (d < p.distance) p = {model_.frames()[spheres_[i].frame].name, o.name, false, d};
      }
    }
    for (std::size_t i = 0; i < spheres_.size(); ++i) {
      for (std::size_t j = i + 1; j < spheres_.size(); ++j) {
        if (!is_self_pair(spheres_[i].body, spheres_[j].body)) continue;
        const double d = (centres_W_[i] - centres_W_[j]).norm() - spheres_[i].radius - spheres_[j].radius;
        if (d < p.distance) {
          p = {model_.frames()[spheres_[i].frame].name, model_.frames()[spheres_[j].frame].name, true, d};
        }
      }
    }
    return p;
  }

 private:
  void add_cover(const CollisionShape& s, double h) {
    switch (s.type) {
      case CollisionShape::Type::Hull:  // the model's own conservative cover
        for (const Eigen::Vector4d& b : s.hull->spheres) {
          spheres_.push_back({s.body, s.frame, s.X_BS * Eigen::Vector3d(b.head<3>()), b[3]});
        }
        break;
      case CollisionShape::Type::Sphere:
        spheres_.push_back({s.body, s.frame, s.X_BS.p, s.radius});
        break;
      case CollisionShape::Type::Capsule: {
        const int k = std::max(2, static_cast<int>(std::ceil(s.length / h)) + 1);
        const double step = s.length / (k - 1);
        for (int i = 0; i < k; ++i) {
          const Eigen::Vector3d c = s.X_BS * Eigen::Vector3d(0, 0, -0.5 * s.length + i * step);
          spheres_.push_back({s.body, s.frame, c, s.radius + 0.5 * step});
        }
        break;
      }
      case CollisionShape::Type::Box: {
        Eigen::Vector3i k;
        Eigen::Vector3d cell;
        for (int a = 0; a < 3; ++a) {  // coarser than capsules: boxes are bases and hands
          k[a] = std::max(1, static_cast<int>(std::ceil(2.0 * s.half_extents[a] / (4.0 * h))));
          cell[a] = 2.0 * s.half_extents[a] / k[a];
        }
        const double r = 0.5 * cell.norm();
        for (int x = 0; x < k.x(); ++x)
          for (int y = 0; y < k.y(); ++y)
            for (int z = 0; z < k.z(); ++z) {
              const Eigen::Vector3d local =
                  -s.half_extents + cell.cwiseProduct(Eigen::Vector3d(x + 0.5, y + 0.5, z + 0.5));
              spheres_.push_back({s.body, s.frame, s.X_BS * local, r});
            }
        break;
      }
    }
  }

  void update(const Eigen::Ref<const Eigen::VectorXd>& q) {
    forward_kinematics(model_, data_, q);
    for (std::size_t i = 0; i < spheres_.size(); ++i)
      centres_W_[i] = data_.X_WB[spheres_[i].body] * spheres_[i].c_B;
  }

  bool is_self_pair(int a, int b) const {
    if (a > b) std::swap(a, b);
    return std::find(self_pairs_.begin(), self_pairs_.end(), std::make_pair(a, b)) != self_pairs_.end();
  }

  // Requires update() (or forward_kinematics and centres) at the current q.
  double body_distance(int a, int b) {
    double best = std::numeric_limits<double>::infinity();
    for (const Sphere& s : spheres_) {
      if (s.body != a) continue;
      const Eigen::Vector3d ca = data_.X_WB[a] * s.c_B;
      for (const Sphere& t : spheres_) {
        if (t.body != b) continue;
        best = std::min(best, (ca - data_.X_WB[b] * t.c_B).norm() - s.radius - t.radius);
      }
    }
    return best;
  }

  const RobotModel& model_;
  RobotData data_;
  std::vector<Obstacle> obstacles_;
  double margin_;
  std::vector<Sphere> spheres_;
  std::vector<Eigen::Vector3d> centres_W_;
  std::vector<Eigen::Vector3d> body_centre_;
  std::vector<double> body_radius_;
  std::vector<std::pair<int, int>> self_pairs_;
  std::int64_t queries_ = 0;
};

}  // namespace nullspace::test
