#include "nullspace/planning/collision_space_checker.hpp"

namespace nullspace {

ClosestPair CollisionSpaceChecker::closest_pair(const Eigen::Ref<const Eigen::VectorXd>& q) {
  const StateCheck c = checker_.check(q);
  ClosestPair p;
  p.distance = c.clearance;
  if (c.shape >= 0) p.link = checker_.link_name(c.shape);
  if (c.obstacle >= 0) {
    p.obstacle = checker_.space().obstacle_name(c.obstacle);
  } else if (c.other_shape >= 0) {
    p.obstacle = checker_.link_name(c.other_shape);
    p.self = true;
  }
  return p;
}

BatchVerdict CollisionSpaceChecker::classify(const double* Q, int n, double lo, double hi,
                                             BatchVerdict* each) {
  if (!has_batch()) return BatchVerdict::Unavailable;
  auto verdict = [](int v) {
    return v == 0 ? BatchVerdict::Clear : (v == 1 ? BatchVerdict::Near : BatchVerdict::Below);
  };
  if (!each) return verdict(static_cast<int>(batch_->classify(Q, n, lo, hi)));
  if (each_.size() < static_cast<std::size_t>(n)) each_.resize(static_cast<std::size_t>(n));
  const BatchVerdict v = verdict(static_cast<int>(batch_->classify(Q, n, lo, hi, each_.data())));
  for (int i = 0; i < n; ++i) each[i] = verdict(each_[static_cast<std::size_t>(i)]);
  return v;
}

}  // namespace nullspace
