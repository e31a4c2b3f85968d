// The joint-velocity side of every controller that commands q̇ (the kinematic and the multi-task
// controllers, through KinematicCommand; the joint tracker of `run`), and the input checks that
// every controller makes first.
//
// Per joint the command must lie in [lo, hi]: the velocity limits (times a scale) intersected
// with the fastest approach to a position limit from which braking at a_b still stops at the
// limit: with D the distance left, v dt + v²/(2 a_b) ≤ D, i.e. v ≤ −a_b dt + √(a_b² dt² + 2 a_b D)
// (one period at v, then the stop), never pushing a joint that is already past a limit further
// out. A command made of a task part and a null-space part is fitted as
// q̇* = s q̇_task + β q̇_null: s ∈ [0, 1] the largest that keeps the task part (and its direction)
// inside the bounds, β ∈ [0, 1] the largest that fits the null-space part into what is left.
// When a part of the task has the higher priority (the avoidance above tracking: a yield, an
// evasive stop), that part q̇_first comes first, q̇* = s₁ q̇_first + s (q̇_task − q̇_first) + β q̇_null:
// s₁ the larger of the first part's own largest scale and the whole task part's (where the rest
// frees joints the first part alone saturates, scaling both alike gives the first more), s and β
// each the largest that keeps the joints inside after the parts before it (the priority-preserving
// scaling of the dynamic controller, and of Flacco, De Luca & Khatib's SNS, IEEE T-RO 31(3) 2015,
// without its re-solve): the tracking that joints cannot afford is given up before the escape,
// and the first part never gets less than one scale for the whole task would give it. Each scale
// is a continuous function of the parts, so the command stays continuous.
// Acceleration: the command sent moves from the last one sent, q̇_prev, towards q̇* by the largest
// γ ∈ [0, 1] with |γ (q̇*_i − q̇_prev,i)| ≤ a_max,i dt for every joint, q̇ = q̇_prev + γ (q̇* − q̇_prev):
// the change keeps its direction, so the command stays a continuous function of its inputs, and
// it never jumps (the ramp of a real arm's interface; see Flacco, De Luca & Khatib, IEEE T-RO
// 31(3) 2015, on shaping commands into velocity and acceleration bounds). Then q̇ is clipped into
// [lo, hi] (the position bounds win over the acceleration limit: counted as a limit exceeded by
// who records the run). a_b = min(max_deceleration, a_max). The protective stop looks one period plus half a
// stop ahead (t_stop = ‖q̇‖∞ / a_max, a braking-distance estimate) for the robot's own approach, and one
// period for a moving obstacle's (braking does not slow the obstacle down). Everything is sized in the
// constructor; no member allocates or throws afterwards.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <span>

#include "nullspace/models/robot_model.hpp"
#include "nullspace/models/types.hpp"
#include "nullspace/reactive/tasks.hpp"

namespace nullspace::reactive {

/// The fastest speed towards a position limit `distance` away (≥ 0) from which one period dt at
/// that speed and then braking at `deceleration` still stop at the limit: the largest v with
/// v dt + v²/(2a) ≤ distance.
double braking_speed(double distance, double deceleration, double dt);

/// How far short of a URDF position limit both controllers bring a joint to rest, rad (m for a
/// prismatic joint): the arm's own motion past what the controller expects — a command applied
/// a few periods late, a joint reading off by its noise — then ends before the limit instead of
/// on the simulated arm's hard stop (docs/faults.md). At most a tenth of the joint's range.
inline constexpr double kPositionLimitMargin = 1e-3;
inline double position_limit_margin(double lower, double upper) {
  if (!std::isfinite(lower) || !std::isfinite(upper)) return kPositionLimitMargin;
  return std::min(kPositionLimitMargin, 0.1 * (upper - lower));
}

/// Raises row·x towards `wanted` with the entries that still have room in [lo_i, hi_i] in the
/// row's direction: the least-norm change of those entries, Δx_F = row_Fᵀ ℓ / ‖row_F‖², clipped,
/// in at most dim passes (each closes the shortfall ℓ or saturates an entry) until ℓ ≤ tolerance
/// (after the saturation in the null space of Flacco, De Luca & Khatib, IEEE T-RO 31(3) 2015, for
/// one row; both controllers' escape along the most threatened normal, at the velocity and at
/// the acceleration level). An entry whose interval is empty has no room; a row·x at or above
/// `wanted` is left as it is. Returns the shortfall left (≥ 0). Never allocates.
double raise_along_row(const Eigen::Ref<const Eigen::RowVectorXd, 0, Eigen::InnerStride<>>& row,
                       double wanted, const Eigen::VectorXd& lo, const Eigen::VectorXd& hi, double tolerance,
                       Eigen::VectorXd& x);

/// Scratch of restore_rows for up to `rows` rows over `dim` entries; sized once.
struct RowRestoreScratch {
  RowRestoreScratch() = default;
  RowRestoreScratch(int rows, int dim)
      : A_free(rows, dim), gram(rows, rows), residual(rows), multipliers(rows), step(dim), fixed(dim) {}
  Eigen::MatrixXd A_free, gram;
  Eigen::VectorXd residual, multipliers, step, fixed;
};

/// Brings A·x towards `wanted` (m rows) within the bounds [lo_i, hi_i], by the least-norm change
/// of the entries with room: Δx_F = A_Fᵀ (A_F A_Fᵀ + ε I)⁻¹ r, r = wanted − A x, ε = 1e-9 of
/// the mean diagonal (against a singular A_F). An entry at a bound that the change would push
/// out of it is fixed and the change solved again without it; otherwise x moves along the change
/// as far as the first bound it meets (so that ‖r‖ never grows), a fixed entry that r now pulls
/// back into its interval is freed, and the next pass solves again, for at most 4 dim + 1
/// passes, until ‖r‖ ≤ tolerance. An entry whose interval is empty is
/// fixed. For a task of m rows this is the saturation in the null space of Flacco, De Luca &
/// Khatib (IEEE T-RO 31(3) 2015): joints clipped at their bounds, the task taken up by the
/// others (raise_along_row is the one-sided, one-row case). Returns ‖r‖ left. Never allocates
/// (scratch sized for at least A's rows and x's size).
double restore_rows(const Eigen::Ref<const Eigen::MatrixXd>& A,
                    const Eigen::Ref<const Eigen::VectorXd>& wanted, const Eigen::VectorXd& lo,
                    const Eigen::VectorXd& hi, double tolerance, RowRestoreScratch& scratch,
                    Eigen::VectorXd& x);

/// The yield's blend weight μ ∈ [0, 1] (both controllers): rising from 0 as the predicted distance
/// `ahead` falls below safety_distance + margin to 1 at safety_distance (at once when margin is 0),
/// and released from `previous` by at most dt / release per tick.
double yield_weight(double ahead, double safety_distance, double margin, double previous, double dt,
                    double release);

/// Whether a robot state can be used: q of the robot's size and finite; q̇ likewise, or empty
/// when `velocity_required` is false.
bool valid_state(const RobotModel& model, const RobotState& state, bool velocity_required);
/// Whether a pose reference is finite.
bool valid_reference(const PoseReference& reference);
/// Whether every proximity pair names a body of the robot, is finite and has a unit normal.
bool valid_pairs(const RobotModel& model, std::span<const ProximityPair> pairs);

class JointVelocityLimits {
 public:
  /// Throws std::invalid_argument unless dt, max_deceleration and every max_acceleration are
  /// positive. max_acceleration: a_max per joint (dim dof), or empty for none (∞).
  JointVelocityLimits(const RobotModel& model, double velocity_scale, double dt, double max_deceleration,
                      const Eigen::VectorXd& max_acceleration = {});

  /// The bounds [lo, hi] at configuration q; only the velocity limits when q is not usable
  /// (wrong size or not finite).
  void set_bounds(const Eigen::VectorXd& q);

  struct Fit {
    double first_scale = 1.0;  // s₁
    double task_scale = 1.0;   // s
    double null_scale = 1.0;   // β
    bool limited = false;      // s₁ < 1, s < 1 or β < 1 on a non-zero part, or γ < 1
    double ramp = 1.0;         // γ, the acceleration limit's share of the change
  };
  /// qd = s qd_task + β qd_null within the bounds, then ramped from the last accepted command
  /// within the acceleration limits (see the file comment).
  Fit fit(const Eigen::VectorXd& qd_task, const Eigen::VectorXd& qd_null, Eigen::VectorXd& qd) const {
    return fit(Eigen::VectorXd(), qd_task, qd_null, qd);
  }
  /// qd = s₁ qd_first + s (qd_task − qd_first) + β qd_null within the bounds, then ramped as
  /// above; qd_first is the part of qd_task with the higher priority (dim dof), or empty for none
  /// (then s₁ = 1 and this is the fit above).
  Fit fit(const Eigen::VectorXd& qd_first, const Eigen::VectorXd& qd_task, const Eigen::VectorXd& qd_null,
          Eigen::VectorXd& qd) const;

  /// Raises row·qd towards `wanted` with the joints that still have room (raise_along_row), within
  /// the bounds and within a_max dt of the last accepted command. Returns the shortfall left.
  /// Never allocates.
  double raise_along(const Eigen::Ref<const Eigen::RowVectorXd, 0, Eigen::InnerStride<>>& row, double wanted,
                     Eigen::VectorXd& qd) const;

  /// qd one deceleration step (a_b dt) nearer rest than the measured velocity, or than the last
  /// accepted command when the measurement is not usable or the joint has an acceleration limit
  /// (the command stays continuous); within the bounds. Accepts it.
  void decelerate(const RobotState& state, Eigen::VectorXd& qd);
  /// Remembers the command sent (the starting point of a deceleration without a measurement).
  void accept(const Eigen::VectorXd& qd) { last_ = qd; }

  /// Whether command qd leaves some critical point closer than safety_distance now, after one
  /// period, or after one period and half a stop (see the file comment).
  bool breaches(const ObstacleTasks& obstacles, const Eigen::VectorXd& qd, double safety_distance) const {
    return breach(obstacles, qd, safety_distance) >= 0;
  }
  /// The critical point (index into obstacles) that breaches worst: of those breaches() counts,
  /// the one with the smallest distance now or ahead; −1 when none does.
  int breach(const ObstacleTasks& obstacles, const Eigen::VectorXd& qd, double safety_distance) const;
  /// The smallest distance of any critical point now or ahead under qd (as breach() predicts
  /// it, over one period plus stop_fraction of a stop, ½ for breach(); +inf without points), and
  /// in `worst` (if given) that point's index (−1 without points). A continuous function of qd
  /// and the distances.
  double look_ahead(const ObstacleTasks& obstacles, const Eigen::VectorXd& qd, int* worst = nullptr,
                    double stop_fraction = 0.5) const;

  const Eigen::VectorXd& lower() const { return lo_; }
  const Eigen::VectorXd& upper() const { return hi_; }
  double dt() const { return dt_; }
  /// a_max per joint (+inf where none is set).
  const Eigen::VectorXd& max_acceleration() const { return amax_; }

 private:
  const RobotModel& model_;
  double dt_, max_deceleration_;
  Eigen::VectorXd vmax_, amax_, lo_, hi_, last_;
  mutable Eigen::VectorXd low_, high_;  // raise_along's intervals
};

}  // namespace nullspace::reactive
