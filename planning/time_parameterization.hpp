// Time parameterization of a joint path: straight segments joined by circular blends (Kunz and
// Stilman, "Time-optimal trajectory generation for path following with bounded acceleration
// and velocity", RSS 2012), timed by reachability analysis on a grid over arc length (Pham and
// Pham, "A new approach to time-optimal path parameterization based on reachability
// analysis", IEEE T-RO 34(3), 2018): the fastest motion along the path, from rest to rest,
// with |q̇_j| ≤ v_j and |q̈_j| ≤ a_j at every grid point.
#pragma once

#include <Eigen/Core>
#include <limits>
#include <vector>

#include "nullspace/models/robot_model.hpp"
#include "nullspace/models/types.hpp"

namespace nullspace {

/// Used where a URDF gives no velocity limit (rad/s or m/s).
constexpr double kDefaultJointVelocity = 1.0;
/// Default acceleration limit per unit of velocity limit (1/s): a joint reaches its top speed
/// from rest in 1 / kDefaultAccelerationPerVelocity seconds.
constexpr double kDefaultAccelerationPerVelocity = 2.0;

struct TimingOptions {
  Eigen::VectorXd velocity;      // limits, dim dof, > 0
  Eigen::VectorXd acceleration;  // limits, dim dof, > 0
  /// Largest joint-space distance (rad, Euclidean) by which a blend may cut a corner.
  double blend_deviation = 0.1;
  /// Largest arc-length step (rad, Euclidean) of the timing grid; also the output spacing.
  double step = 0.02;
};

/// Velocity limits from the model (kDefaultJointVelocity where it has none) scaled by
/// velocity_scale, accelerations kDefaultAccelerationPerVelocity times those.
TimingOptions default_timing(const RobotModel& model, double velocity_scale = 1.0);

/// A continuous joint path through waypoints: straight segments and, at corners, circular
/// arcs tangent to both segments. Parameterized by Euclidean arc length s ∈ [0, length()].
class BlendedPath {
 public:
  struct Piece {
    bool arc = false;
    double s0 = 0.0;      // arc length at the piece's start
    double length = 0.0;  // arc length of the piece
    int corner = -1;      // arc: index of the waypoint it rounds
    Eigen::VectorXd p;    // line: start point; arc: centre
    Eigen::VectorXd u;    // line: unit direction; arc: unit vector from the centre to the start
    Eigen::VectorXd w;    // arc: unit tangent at the start (orthogonal to u)
    double radius = 0.0;  // arc
  };

  /// waypoints (at least one, each dim dof; consecutive duplicates are dropped) and, per
  /// waypoint, the largest distance a blend may cut its corner (first and last unused; ≤ 0:
  /// no blend, the motion stops at that corner).
  BlendedPath(const std::vector<Eigen::VectorXd>& waypoints, const std::vector<double>& deviation);

  double length() const { return length_; }
  int dof() const { return dof_; }
  const std::vector<Piece>& pieces() const { return pieces_; }
  /// Waypoints kept (after dropping duplicates); corner indices refer to these.
  const std::vector<Eigen::VectorXd>& waypoints() const { return waypoints_; }
  /// Index of the input waypoint each kept waypoint came from.
  const std::vector<int>& waypoint_source() const { return source_; }

  /// q(s), q'(s), q''(s) of piece k at arc length s (in that piece's range).
  void eval(int k, double s, Eigen::Ref<Eigen::VectorXd> q, Eigen::Ref<Eigen::VectorXd> dq,
            Eigen::Ref<Eigen::VectorXd> ddq) const;
  void position(int k, double s, Eigen::Ref<Eigen::VectorXd> q) const;

 private:
  int dof_ = 0;
  double length_ = 0.0;
  std::vector<Eigen::VectorXd> waypoints_;
  std::vector<int> source_;
  std::vector<Piece> pieces_;
};

namespace detail {
// One stage of the reachability analysis (internal; here for the tests): with x = ṡ² at its
// start and u = s̈ over it, lower[i](x) ≤ u ≤ upper[k](x) for every bound, each affine in x,
// and x ≤ x_max. Views into the caller's arrays.
struct Affine {
  double c, d;  // c + d·x
  double at(double x) const { return c + d * x; }
};
struct StageBounds {
  Affine* lower = nullptr;
  Affine* upper = nullptr;
  int lower_count = 0, upper_count = 0;
  double x_max = std::numeric_limits<double>::infinity();
  void add(Affine lo, Affine hi) {
    lower[lower_count++] = lo;
    upper[upper_count++] = hi;
  }
};
/// The largest x in [0, min(x_cap, x_max)] for which some u satisfies every bound (0 always
/// does), by Newton steps from the right on the active pair of bounds.
double feasible_max(const StageBounds& b, double x_cap);
/// The same, pair by pair: each pair of a lower and an upper bound whose gap closes as x grows
/// caps x where they cross (the reference the tests compare feasible_max with).
double feasible_max_pairwise(const StageBounds& b, double x_cap);
}  // namespace detail

/// The fastest rest-to-rest timing of the path within the limits, sampled on a grid of at
/// most options.step in arc length (every piece boundary is a grid point). Corners without a
/// blend are passed at rest. Points carry t, q and q̇.
JointTrajectory time_parameterize(const BlendedPath& path, const TimingOptions& options,
                                  const std::vector<std::string>& joint_names);

}  // namespace nullspace
