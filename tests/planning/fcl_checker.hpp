// FCL as a StateChecker: the robot's collision shapes (spheres, capsules, boxes) and the
// scene's primitive obstacles as FCL objects in dynamic AABB trees, the way MoveIt checks
// known objects. Used as the independent re-check of planned paths and as the baseline of the
// planning benchmark (the same OMPL planner, FCL doing the distance queries).
#pragma once

#include <fcl/broadphase/broadphase_dynamic_AABB_tree.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/distance.h>

#include <Eigen/Core>
#include <algorithm>
#include <limits>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "fcl_shapes.hpp"
#include "nullspace/models/kinematics.hpp"
#include "nullspace/models/robot_data.hpp"
#include "nullspace/models/robot_model.hpp"
#include "nullspace/planning/state_checker.hpp"
#include "nullspace/world/obstacle.hpp"

namespace nullspace::test {

class FclChecker : public StateChecker {
 public:
  /// self_pairs: robot body pairs (a < b) checked against each other.
  FclChecker(const RobotModel& model, const std::vector<Obstacle>& obstacles, double margin,
             std::vector<std::pair<int, int>> self_pairs)
      : model_(model), data_(model), margin_(margin) {
    self_.assign(model.num_bodies() * model.num_bodies(), 0);
    for (auto [a, b] : self_pairs) self_[a * model.num_bodies() + b] = self_[b * model.num_bodies() + a] = 1;
    for (const CollisionShape& s : model.collision_shapes()) {
      robot_.push_back(std::make_unique<fcl::CollisionObjectd>(fcl_geometry(s)));
      robot_.back()->setUserData(reinterpret_cast<void*>(static_cast<std::intptr_t>(robot_.size() - 1)));
    }
    for (const Obstacle& o : obstacles) {
      if (!o.known || !o.primitive()) continue;
      auto g = fcl_geometry(o);
      if (!g) continue;
      auto obj = std::make_unique<fcl::CollisionObjectd>(std::move(g), to_fcl(o.X_WO));
      obj->computeAABB();
      obj->setUserData(
          reinterpret_cast<void*>(static_cast<std::intptr_t>(-1 - static_cast<int>(names_.size()))));
      names_.push_back(o.name);
      world_.push_back(std::move(obj));
    }
    for (auto& o : world_) world_manager_.registerObject(o.get());
    world_manager_.setup();
    for (auto& o : robot_) robot_manager_.registerObject(o.get());
    robot_manager_.setup();
  }

  int dof() const override { return model_.dof(); }
  double margin() const override { return margin_; }
  std::int64_t queries() const { return queries_; }

  double clearance(const Eigen::Ref<const Eigen::VectorXd>& q,
                   double = std::numeric_limits<double>::infinity()) override {
    ++queries_;
    update(q);
    Query query{this};
    world_manager_.distance(&robot_manager_, &query, &FclChecker::distance_callback);
    robot_manager_.distance(&query, &FclChecker::distance_callback);
    return query.best;
  }

  ClosestPair closest_pair(const Eigen::Ref<const Eigen::VectorXd>& q) override {
    update(q);
    Query query{this};
    world_manager_.distance(&robot_manager_, &query, &FclChecker::distance_callback);
    robot_manager_.distance(&query, &FclChecker::distance_callback);
    ClosestPair p;
    p.distance = query.best;
    if (query.a >= 0) p.link = model_.frames()[model_.collision_shapes()[query.a].frame].name;
    if (query.b < 0) {
      p.obstacle = names_[-1 - query.b];
    } else if (query.b >= 0 && query.b < static_cast<int>(robot_.size())) {
      p.obstacle = model_.frames()[model_.collision_shapes()[query.b].frame].name;
      p.self = true;
    }
    return p;
  }

  /// True if any robot shape touches an obstacle or a checked self pair (FCL collide).
  bool in_collision(const Eigen::Ref<const Eigen::VectorXd>& q) {
    update(q);
    Query query{this};
    world_manager_.collide(&robot_manager_, &query, &FclChecker::collision_callback);
    if (!query.hit) robot_manager_.collide(&query, &FclChecker::collision_callback);
    return query.hit;
  }

 private:
  struct Query {
    FclChecker* self;
    double best = std::numeric_limits<double>::infinity();
    int a = -1, b = 0;  // shape index; b: shape index (self) or −1 − obstacle index
    bool hit = false;
  };

  static int id(fcl::CollisionObjectd* o) {
    return static_cast<int>(reinterpret_cast<std::intptr_t>(o->getUserData()));
  }

  // Robot–obstacle pairs always; robot–robot pairs only between the configured bodies.
  bool wanted(int i, int j) const {
    if (i < 0 || j < 0) return i >= 0 || j >= 0;
    const int bi = model_.collision_shapes()[i].body, bj = model_.collision_shapes()[j].body;
    return self_[bi * model_.num_bodies() + bj] != 0;
  }

  static bool distance_callback(fcl::CollisionObjectd* o1, fcl::CollisionObjectd* o2, void* data,
                                double& dist) {
    auto* q = static_cast<Query*>(data);
    int i = id(o1), j = id(o2);
    if (!q->self->wanted(i, j)) {
      dist = q->best;
      return false;
    }
    fcl::DistanceRequestd request;
    request.enable_signed_distance = true;
    fcl::DistanceResultd result;
    const double d = fcl::distance(o1, o2, request, result);
    if (d < q->best) {
      q->best = d;
      if (i < 0) std::swap(i, j);
      q->a = i;
      q->b = j;
    }
    dist = q->best;
    return false;
  }

  static bool collision_callback(fcl::CollisionObjectd* o1, fcl::CollisionObjectd* o2, void* data) {
    auto* q = static_cast<Query*>(data);
    if (q->hit) return true;
    if (!q->self->wanted(id(o1), id(o2))) return false;
    fcl::CollisionRequestd request;
    fcl::CollisionResultd result;
    fcl::collide(o1, o2, request, result);
    q->hit = result.isCollision();
    return q->hit;
  }

  void update(const Eigen::Ref<const Eigen::VectorXd>& q) {
    forward_kinematics(model_, data_, q);
    const auto& shapes = model_.collision_shapes();
    for (std::size_t i = 0; i < shapes.size(); ++i) {
      robot_[i]->setTransform(to_fcl(data_.X_WB[shapes[i].body] * shapes[i].X_BS));
      robot_[i]->computeAABB();
    }
    robot_manager_.update();
  }

  const RobotModel& model_;
  RobotData data_;
  double margin_;
  std::vector<char> self_;
  std::vector<std::unique_ptr<fcl::CollisionObjectd>> robot_, world_;
  std::vector<std::string> names_;
  fcl::DynamicAABBTreeCollisionManagerd world_manager_, robot_manager_;
  std::int64_t queries_ = 0;
};

}  // namespace nullspace::test
