// The planner's view of world/'s collision space: a StateChecker on a CollisionChecker
// (exact primitives and the distance field of the known obstacles, self pairs, the scene's
// margin). The CollisionChecker's clearance is a lower bound on the true distance of the
// robot's collision geometry (its voxel samples lie inside the elements), which is what the
// planner's motion certificates need. Robots made of spheres among known primitives also get
// the batch path (world/sphere_batch.hpp: four configurations per SIMD pass).
#pragma once

#include <memory>
#include <vector>

#include "nullspace/planning/state_checker.hpp"
#include "nullspace/world/collision_checker.hpp"
#include "nullspace/world/sphere_batch.hpp"

namespace nullspace {

class CollisionSpaceChecker : public StateChecker {
 public:
  /// The checker must outlive this adapter.
  explicit CollisionSpaceChecker(CollisionChecker& checker)
      : checker_(checker), batch_(SphereBatchChecker::make(checker)) {
    each_.reserve(1024);
  }

  int dof() const override { return checker_.model().dof(); }
  double clearance(const Eigen::Ref<const Eigen::VectorXd>& q,
                   double cap = std::numeric_limits<double>::infinity()) override {
    return checker_.clearance(q, cap);
  }
  double margin() const override { return checker_.margin(); }
  ClosestPair closest_pair(const Eigen::Ref<const Eigen::VectorXd>& q) override;
  BatchVerdict classify(const double* Q, int n, double lo, double hi, BatchVerdict* each = nullptr) override;
  bool clearances(const double* Q, int n, const double* caps, double stop, double* out) override {
    return has_batch() ? batch_->clearances(Q, n, caps, stop, out)
                       : StateChecker::clearances(Q, n, caps, stop, out);
  }

  CollisionChecker& checker() { return checker_; }
  /// True when the batch path exists (and is switched on).
  bool has_batch() const { return batch_ != nullptr && batch_on_; }
  /// Switches the batch path off (the scalar path answers everything) or back on.
  void set_batch(bool on) { batch_on_ = on; }

 private:
  CollisionChecker& checker_;
  std::unique_ptr<SphereBatchChecker> batch_;
  bool batch_on_ = true;
  std::vector<unsigned char> each_;  // per-configuration verdicts of the batch path
};

}  // namespace nullspace
