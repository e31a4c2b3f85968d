#include "nullspace/planning/ompl_adapter.hpp"

#include <ompl/geometric/planners/est/EST.h>
#include <ompl/geometric/planners/informedtrees/BITstar.h>
#include <ompl/geometric/planners/kpiece/KPIECE1.h>
#include <ompl/geometric/planners/prm/LazyPRM.h>
#include <ompl/geometric/planners/prm/PRM.h>
#include <ompl/geometric/planners/prm/PRMstar.h>
#include <ompl/geometric/planners/rrt/InformedRRTstar.h>
#include <ompl/geometric/planners/rrt/RRT.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/geometric/planners/rrt/RRTstar.h>

#include <cmath>
#include <cstring>
#include <numbers>

#include "nullspace/planning/flat_nearest_neighbors.hpp"
#include "nullspace/planning/motion_bound.hpp"

namespace nullspace::ompl_adapter {
namespace {

constexpr double kPi = std::numbers::pi;

// A uniform sampler with its own seed (OMPL's global seed can be set only once per process).
class SeededSampler : public ob::RealVectorStateSampler {
 public:
  SeededSampler(const ob::StateSpace* space, std::uint32_t seed) : ob::RealVectorStateSampler(space) {
    rng_.setLocalSeed(seed);
  }
};

std::uint32_t mix(std::uint32_t seed, std::uint32_t k) {
  std::uint64_t z = (static_cast<std::uint64_t>(seed) << 32) ^ (k + 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  z ^= z >> 31;
  const auto s = static_cast<std::uint32_t>(z);
  return s == 0 ? 1u : s;  // OMPL ignores a zero seed
}

}  // namespace

JointStateSpace::JointStateSpace(const RobotModel& model, std::uint32_t seed)
    : ob::RealVectorStateSpace(model.dof()), wraps_(model.dof(), 0), seed_(seed) {
  ob::RealVectorBounds bounds(model.dof());
  for (int i = 0; i < model.dof(); ++i) {
    const Joint& j = model.joints()[i];
    if (j.type == JointType::Continuous) {
      wraps_[i] = 1;
      any_wraps_ = true;
      bounds.setLow(i, -kPi);
      bounds.setHigh(i, kPi);
    } else {
      bounds.setLow(i, j.lower);
      bounds.setHigh(i, j.upper);
    }
    setDimensionName(i, j.name);
  }
  setBounds(bounds);
  setName("Joints");
}

double JointStateSpace::distance(const ob::State* a, const ob::State* b) const {
  const double* x = a->as<StateType>()->values;
  const double* y = b->as<StateType>()->values;
  double d2 = 0.0;
  // any_wraps_ first: without a continuous joint the per-joint test is never read (the loop is
  // unswitched on it), which the nearest-neighbour searches of the planners that use GNAT feel.
  for (unsigned int i = 0; i < dimension_; ++i) {
    double d = y[i] - x[i];
    if (any_wraps_ && wraps_[i]) d = wrap_angle(d);
    d2 += d * d;
  }
  return std::sqrt(d2);
}

void JointStateSpace::interpolate(const ob::State* from, const ob::State* to, double t,
                                  ob::State* state) const {
  const double* x = from->as<StateType>()->values;
  const double* y = to->as<StateType>()->values;
  double* z = state->as<StateType>()->values;
  for (unsigned int i = 0; i < dimension_; ++i) {
    z[i] = wraps_[i] ? wrap_angle(x[i] + t * wrap_angle(y[i] - x[i])) : x[i] + t * (y[i] - x[i]);
  }
}

void JointStateSpace::enforceBounds(ob::State* state) const {
  double* z = state->as<StateType>()->values;
  for (unsigned int i = 0; i < dimension_; ++i) {
    z[i] = wraps_[i] ? wrap_angle(z[i]) : std::clamp(z[i], bounds_.low[i], bounds_.high[i]);
  }
}

bool JointStateSpace::satisfiesBounds(const ob::State* state) const {
  const double* z = state->as<StateType>()->values;
  for (unsigned int i = 0; i < dimension_; ++i) {
    if (wraps_[i]) {
      if (!std::isfinite(z[i])) return false;
    } else if (z[i] < bounds_.low[i] - 1e-12 || z[i] > bounds_.high[i] + 1e-12) {
      return false;
    }
  }
  return true;
}

double JointStateSpace::getMaximumExtent() const {
  double e2 = 0.0;
  for (unsigned int i = 0; i < dimension_; ++i) {
    const double e = wraps_[i] ? kPi : bounds_.high[i] - bounds_.low[i];
    e2 += e * e;
  }
  return std::sqrt(e2);
}

ob::StateSamplerPtr JointStateSpace::allocDefaultStateSampler() const {
  return std::make_shared<SeededSampler>(this, mix(seed_, samplers_++));
}

std::uint64_t ClearanceCache::hash(const double* q) const {
  std::uint64_t h = 1469598103934665603ULL;
  for (int i = 0; i < dof_; ++i) {
    std::uint64_t bits;
    std::memcpy(&bits, &q[i], sizeof bits);
    h ^= bits + 0x9e3779b97f4a7c15ULL + (h << 6) + (h >> 2);
  }
  return h;
}

bool ClearanceCache::find(const double* q, double& clearance) const {
  const auto it = map_.find(hash(q));
  if (it == map_.end() || std::memcmp(values_.data() + it->second.at, q, sizeof(double) * dof_) != 0)
    return false;
  clearance = it->second.clearance;
  return true;
}

void ClearanceCache::insert(const double* q, double clearance) {
  if (map_.size() > (1u << 18)) clear();
  Entry& e = map_[hash(q)];
  e.at = values_.size();
  values_.insert(values_.end(), q, q + dof_);
  e.clearance = clearance;
}

double CheckContext::clearance(const double* q) {
  double c;
  if (cache.find(q, c)) return c;
  c = certifier.clearance(Eigen::Map<const Eigen::VectorXd>(q, certifier.bound().dof()));
  cache.insert(q, c);
  return c;
}

bool CheckContext::motion(const double* a, const double* b) {
  const int n = certifier.bound().dof();
  const Eigen::Map<const Eigen::VectorXd> qa(a, n), qb(b, n);
  switch (certifier.straight_batch(qa, qb, valid_threshold)) {
    case MotionCertifier::Decision::Valid:
      return true;
    case MotionCertifier::Decision::Invalid:
      return false;
    case MotionCertifier::Decision::Unknown:
      break;
  }
  const double ca = clearance(a);
  const double cb = clearance(b);
  return ca >= valid_threshold && cb >= valid_threshold && certifier.straight(qa, qb, ca, cb);
}

ValidityChecker::ValidityChecker(const ob::SpaceInformationPtr& si, CheckContext& context)
    : ob::StateValidityChecker(si), context_(context), dof_(static_cast<int>(si->getStateDimension())) {
  specs_.clearanceComputationType = ob::StateValidityCheckerSpecs::EXACT;
}

bool ValidityChecker::isValid(const ob::State* state) const {
  const double* q = state->as<ob::RealVectorStateSpace::StateType>()->values;
  switch (context_.certifier.checker().classify(q, 1, context_.valid_threshold, context_.valid_threshold)) {
    case BatchVerdict::Clear:
      return true;
    case BatchVerdict::Below:
      return false;
    default:
      break;
  }
  return context_.clearance(q) >= context_.valid_threshold;
}

double ValidityChecker::clearance(const ob::State* state) const {
  return context_.clearance(state->as<ob::RealVectorStateSpace::StateType>()->values);
}

CertifiedMotionValidator::CertifiedMotionValidator(const ob::SpaceInformationPtr& si, CheckContext& context)
    : ob::MotionValidator(si),
      context_(context),
      dof_(static_cast<int>(si->getStateDimension())),
      last_q_(dof_) {}

bool CertifiedMotionValidator::checkMotion(const ob::State* s1, const ob::State* s2) const {
  const bool ok = context_.motion(s1->as<ob::RealVectorStateSpace::StateType>()->values,
                                  s2->as<ob::RealVectorStateSpace::StateType>()->values);
  if (ok) {
    ++valid_;
  } else {
    ++invalid_;
  }
  return ok;
}

bool CertifiedMotionValidator::checkMotion(const ob::State* s1, const ob::State* s2,
                                           std::pair<ob::State*, double>& last_valid) const {
  const double* a = s1->as<ob::RealVectorStateSpace::StateType>()->values;
  const double* b = s2->as<ob::RealVectorStateSpace::StateType>()->values;
  const double ca = context_.clearance(a);
  const double cb = context_.clearance(b);
  double fraction = 0.0;
  bool ok = false;
  if (ca >= context_.valid_threshold) {
    ok = context_.certifier.straight_prefix(Eigen::Map<const Eigen::VectorXd>(a, dof_),
                                            Eigen::Map<const Eigen::VectorXd>(b, dof_), ca,
                                            cb >= context_.valid_threshold ? cb : -1.0, fraction, last_q_);
  } else {
    last_q_ = Eigen::Map<const Eigen::VectorXd>(a, dof_);
  }
  if (ok) {
    ++valid_;
  } else {
    if (last_valid.first != nullptr) {
      values(last_valid.first, dof_) = last_q_;
    }
    last_valid.second = fraction;
    ++invalid_;
  }
  return ok;
}

namespace {

// A tree planner with the longest motion `range` (0: OMPL's default).
template <class Planner>
ob::PlannerPtr with_range(std::shared_ptr<Planner> planner, double range) {
  if (range > 0) planner->setRange(range);
  return planner;
}

// A tree planner that only asks for the nearest node: with FlatNearest trees where the joint
// space's distance is the plain Euclidean one (flat_dof > 0), with OMPL's GNAT otherwise.
template <class Planner>
std::shared_ptr<Planner> nearest_node_planner(const ob::SpaceInformationPtr& si, int flat_dof) {
  if (auto planner = make_with_flat_nearest<Planner>(flat_dof, si)) return planner;
  return std::make_shared<Planner>(si);
}

}  // namespace

ob::PlannerPtr make_planner(const std::string& name, const ob::SpaceInformationPtr& si, double range) {
  namespace og = ompl::geometric;
  const auto joints = std::dynamic_pointer_cast<const JointStateSpace>(si->getStateSpace());
  const int flat_dof = joints && !joints->any_wraps() ? static_cast<int>(joints->getDimension()) : 0;
  if (name == "rrtconnect") return with_range(nearest_node_planner<og::RRTConnect>(si, flat_dof), range);
  if (name == "rrt") return with_range(nearest_node_planner<og::RRT>(si, flat_dof), range);
  if (name == "rrtstar") return with_range(std::make_shared<og::RRTstar>(si), range);
  if (name == "informedrrtstar") return with_range(std::make_shared<og::InformedRRTstar>(si), range);
  if (name == "bitstar") return std::make_shared<og::BITstar>(si);
  if (name == "prm") return std::make_shared<og::PRM>(si);
  if (name == "prmstar") return std::make_shared<og::PRMstar>(si);
  // Its range is the roadmap's connection radius, not a tree's step: a step-sized radius leaves
  // a 7-D roadmap without edges for seconds, so it keeps OMPL's default (a fraction of the
  // space's extent) and the motion validator certifies its long edges.
  if (name == "lazyprm") return std::make_shared<og::LazyPRM>(si);
  if (name == "kpiece") return with_range(std::make_shared<og::KPIECE1>(si), range);
  if (name == "est") return with_range(std::make_shared<og::EST>(si), range);
  return nullptr;
}

}  // namespace nullspace::ompl_adapter
