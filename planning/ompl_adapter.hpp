// The OMPL side of the planner (internal to planning/; OMPL's shared_ptr style stays here):
// the joint space, the validity checker and the certified motion validator on a StateChecker,
// and planners by name.
#pragma once

#include <ompl/base/MotionValidator.h>
#include <ompl/base/Planner.h>
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/StateValidityChecker.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <unordered_map>
#include <vector>

#include "nullspace/models/robot_model.hpp"
#include "nullspace/planning/motion_certifier.hpp"

namespace nullspace::ompl_adapter {

namespace ob = ompl::base;

/// One dimension per actuated joint, bounded by the joint limits; continuous joints span
/// [−π, π) and wrap (distance and interpolation take the shorter arc). Samplers it allocates
/// are seeded from `seed` and their allocation count, so a plan's samples do not depend on
/// what else ran in the process.
class JointStateSpace : public ob::RealVectorStateSpace {
 public:
  JointStateSpace(const RobotModel& model, std::uint32_t seed);

  bool wraps(unsigned int i) const { return wraps_[i] != 0; }
  /// True with a continuous joint (the distance is not the plain Euclidean one then).
  bool any_wraps() const { return any_wraps_; }
  double distance(const ob::State* a, const ob::State* b) const override;
  void interpolate(const ob::State* from, const ob::State* to, double t, ob::State* state) const override;
  void enforceBounds(ob::State* state) const override;
  bool satisfiesBounds(const ob::State* state) const override;
  double getMaximumExtent() const override;
  ob::StateSamplerPtr allocDefaultStateSampler() const override;

 private:
  std::vector<char> wraps_;
  bool any_wraps_ = false;
  std::uint32_t seed_;
  mutable std::uint32_t samplers_ = 0;
};

/// Joint values of a state.
inline Eigen::Map<const Eigen::VectorXd> values(const ob::State* s, int n) {
  return {s->as<ob::RealVectorStateSpace::StateType>()->values, n};
}
inline Eigen::Map<Eigen::VectorXd> values(ob::State* s, int n) {
  return {s->as<ob::RealVectorStateSpace::StateType>()->values, n};
}

/// Exact clearances of configurations already seen (tree nodes are checked again and again as
/// the start of new motions). Keyed by the configuration's bits.
class ClearanceCache {
 public:
  explicit ClearanceCache(int dof) : dof_(dof) {}
  bool find(const double* q, double& clearance) const;
  void insert(const double* q, double clearance);
  void clear() {
    map_.clear();
    values_.clear();
  }

 private:
  std::uint64_t hash(const double* q) const;
  struct Entry {
    std::size_t at;  // the configuration's first value in values_
    double clearance;
  };
  int dof_;
  std::unordered_map<std::uint64_t, Entry> map_;
  std::vector<double> values_;  // the configurations of the entries, one after another
};

/// What the validity checker and the motion validator share.
struct CheckContext {
  CheckContext(MotionCertifier& c, double threshold)
      : certifier(c), valid_threshold(threshold), cache(c.bound().dof()) {}
  MotionCertifier& certifier;
  double valid_threshold;  // a state is valid when its clearance is at least this
  ClearanceCache cache;
  /// Exact clearance of q, through the cache.
  double clearance(const double* q);
  /// True if the straight motion a → b is certified: the batch path first
  /// (MotionCertifier::straight_batch), the exact one where it cannot decide.
  bool motion(const double* a, const double* b);
};

class ValidityChecker : public ob::StateValidityChecker {
 public:
  ValidityChecker(const ob::SpaceInformationPtr& si, CheckContext& context);
  bool isValid(const ob::State* state) const override;
  double clearance(const ob::State* state) const override;

 private:
  CheckContext& context_;
  int dof_;
};

/// Straight motions (with wrapping joints) certified by MotionCertifier: never misses an
/// obstacle between checks.
class CertifiedMotionValidator : public ob::MotionValidator {
 public:
  CertifiedMotionValidator(const ob::SpaceInformationPtr& si, CheckContext& context);
  bool checkMotion(const ob::State* s1, const ob::State* s2) const override;
  bool checkMotion(const ob::State* s1, const ob::State* s2,
                   std::pair<ob::State*, double>& last_valid) const override;

 private:
  CheckContext& context_;
  int dof_;
  mutable Eigen::VectorXd last_q_;
};

/// Allocates a planner by name; nullptr for an unknown name. range > 0 sets the tree
/// planners' maximum motion length (rad, in OMPL's joint-space metric).
ob::PlannerPtr make_planner(const std::string& name, const ob::SpaceInformationPtr& si, double range);

}  // namespace nullspace::ompl_adapter
