// What the planner needs from a collision space: the clearance of a configuration and, for
// messages, the closest pair. planning/ sees world/'s collision space only through this
// interface (an adapter implements it); the tests implement it too.
#pragma once

#include <Eigen/Core>
#include <limits>
#include <string>

namespace nullspace {

/// What a batch query found (StateChecker::classify).
enum class BatchVerdict {
  Clear,       // every clearance ≥ hi
  Near,        // some in [lo, hi), none below lo
  Below,       // some below lo
  Unavailable  // the checker has no batch path: ask clearance() one configuration at a time
};

/// The pair that decides a configuration's clearance, named for messages.
struct ClosestPair {
  std::string link;      // robot link (URDF name)
  std::string obstacle;  // obstacle name, or the other link for a self-collision
  bool self = false;     // true if `obstacle` is a robot link
  double distance = std::numeric_limits<double>::infinity();  // signed, m (negative: penetration)
};

class StateChecker {
 public:
  virtual ~StateChecker() = default;

  /// Number of joint coordinates a configuration has.
  virtual int dof() const = 0;

  /// The clearance of q (dim dof): a lower bound on the smallest signed distance, in metres,
  /// over every checked robot–obstacle pair and every checked self pair (negative when
  /// something penetrates). Exact, or conservative, below `cap`; any value ≥ cap may be
  /// returned when the clearance is at least cap, which lets an implementation skip far
  /// pairs. The planner's motion certificates rely on it: the smallest distance over those
  /// pairs must not be larger than what this returns (see docs/planning.md).
  virtual double clearance(const Eigen::Ref<const Eigen::VectorXd>& q,
                           double cap = std::numeric_limits<double>::infinity()) = 0;

  /// The validity margin, m: a configuration is valid when clearance(q) ≥ margin() (and it is
  /// within the joint limits, which the planner enforces itself).
  virtual double margin() const = 0;

  /// The pair with the smallest distance at q, with names (slow path, for messages).
  virtual ClosestPair closest_pair(const Eigen::Ref<const Eigen::VectorXd>& q) = 0;

  /// clearance(q_i, caps[i]) of the n configurations of Q (one after another, dof values
  /// each) into out; it may stop once one is below `stop`, and then returns false (the outputs
  /// from there on are incomplete). Checkers with a batch path evaluate many at a time; this
  /// default asks clearance() one configuration after another.
  virtual bool clearances(const double* Q, int n, const double* caps, double stop, double* out) {
    const int k = dof();
    for (int i = 0; i < n; ++i) {
      out[i] =
          clearance(Eigen::Map<const Eigen::VectorXd>(Q + static_cast<std::ptrdiff_t>(i) * k, k), caps[i]);
      if (out[i] < stop) return false;
    }
    return true;
  }

  /// The batch path, for checkers that evaluate many configurations at once (SIMD lanes):
  /// Q holds n configurations one after another (dof values each); the verdict says whether
  /// every clearance (as clearance() defines it) is ≥ hi, some lies in [lo, hi), or some is
  /// below lo, for 0 ≤ lo ≤ hi. Evaluation may stop once a configuration below lo is found,
  /// so callers order Q to find collisions early. With `each` (n entries), each
  /// configuration's own verdict too (Clear, Near or Below); where evaluation stopped early,
  /// the entries it did not finish say Below.
  /// The default has no batch path.
  virtual BatchVerdict classify(const double* Q, int n, double lo, double hi, BatchVerdict* each = nullptr) {
    (void)Q, (void)n, (void)lo, (void)hi, (void)each;
    return BatchVerdict::Unavailable;
  }
};

}  // namespace nullspace
