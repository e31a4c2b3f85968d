// The planner's view of world/'s collision space: a StateChecker on a CollisionChecker
// (exact primitives and the distance field of the known obstacles, self pairs, the scene's
// margin). The CollisionChecker's clearance is a lower bound on the true distance of the
// robot's collision geometry (its voxel samples lie inside the elements), which is what the
// planner's motion certificates need.
#pragma once

#include "nullspace/planning/state_checker.hpp"
#include "nullspace/world/collision_checker.hpp"

namespace nullspace {

class CollisionSpaceChecker : public StateChecker {
 public:
  /// The checker must outlive this adapter.
  explicit CollisionSpaceChecker(CollisionChecker& checker) : checker_(checker) {}

  int dof() const override { return checker_.model().dof(); }
  double clearance(const Eigen::Ref<const Eigen::VectorXd>& q,
                   double cap = std::numeric_limits<double>::infinity()) override {
    return checker_.clearance(q, cap);
  }
  double margin() const override { return checker_.margin(); }
  ClosestPair closest_pair(const Eigen::Ref<const Eigen::VectorXd>& q) override;

  CollisionChecker& checker() { return checker_; }

 private:
  CollisionChecker& checker_;
};

}  // namespace nullspace
