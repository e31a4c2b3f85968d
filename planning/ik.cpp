#include "nullspace/planning/ik.hpp"

#include <Eigen/Cholesky>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

#include "nullspace/models/kinematics.hpp"
#include "nullspace/models/robot_data.hpp"
#include "nullspace/world/scene.hpp"

namespace nullspace {
namespace {

struct Range {
  double lo, hi;
};

Range joint_range(const Joint& j) {
  if (j.bounded()) return {j.lower, j.upper};
  return {-std::numbers::pi, std::numbers::pi};
}

// Controlled rows of the 6-D error [p_G − p; rotation_error(R_G, R)] and of the Jacobian.
void error_and_jacobian(const RobotModel& model, RobotData& data, const PoseTarget& target,
                        const Eigen::VectorXd& q, Eigen::VectorXd& e, Eigen::MatrixXd* J, double& position,
                        double& orientation) {
  forward_kinematics(model, data, q);
  const Transform X_WT = frame_pose(model, data, target.frame) * target.X_FT;
  Vector6d err;
  err.head<3>() = target.X_WG.p - X_WT.p;
  err.tail<3>() = rotation_error(target.X_WG.R, X_WT.R);
  const int m = static_cast<int>(target.axes.size());
  e.resize(m);
  double p2 = 0.0, o2 = 0.0;
  for (int r = 0; r < m; ++r) {
    const int a = target.axes[r];
    e[r] = err[a];
    (a < 3 ? p2 : o2) += err[a] * err[a];
  }
  position = std::sqrt(p2);
  orientation = std::sqrt(o2);
  if (J) {
    Matrix6Xd full(6, model.dof());
    frame_jacobian(model, data, target.frame, full, target.X_FT.p);
    J->resize(m, model.dof());
    for (int r = 0; r < m; ++r) J->row(r) = full.row(target.axes[r]);
  }
}

}  // namespace

void pose_error(const RobotModel& model, const PoseTarget& target, const Eigen::VectorXd& q, double& position,
                double& orientation) {
  RobotData data(model);
  Eigen::VectorXd e;
  error_and_jacobian(model, data, target, q, e, nullptr, position, orientation);
}

PoseTarget pose_target(const Scene& scene) {
  PoseTarget target;
  target.frame = scene.robot.tip_frame;
  target.X_FT = scene.robot.X_TO;
  target.X_WG = scene.goal.X_WG;
  target.axes = scene.goal.axes;
  target.position_tolerance = scene.goal.position_tolerance;
  target.orientation_tolerance = scene.goal.orientation_tolerance;
  return target;
}

IkResult solve_pose_goal(const RobotModel& model, const PoseTarget& target, const Eigen::VectorXd& first_seed,
                         StateChecker* checker, double valid_threshold, const IkOptions& options) {
  const int n = model.dof();
  RobotData data(model);
  IkResult result;
  std::mt19937 rng(options.seed);
  std::vector<Range> ranges;
  for (const Joint& j : model.joints()) ranges.push_back(joint_range(j));
  // Converge well inside the tolerances, so that rounding never puts a goal outside them.
  const double p_goal = 0.1 * target.position_tolerance, o_goal = 0.1 * target.orientation_tolerance;
  Eigen::VectorXd e, q(n), dq(n), grad(n);
  Eigen::MatrixXd J;
  for (int seed = 0;
       seed < options.seeds && static_cast<int>(result.solutions.size()) < options.max_solutions; ++seed) {
    if (seed == 0 && first_seed.size() == n) {
      q = first_seed;
    } else {
      for (int i = 0; i < n; ++i) {
        const double mid = 0.5 * (ranges[i].lo + ranges[i].hi), half = 0.45 * (ranges[i].hi - ranges[i].lo);
        q[i] = std::uniform_real_distribution<double>(mid - half, mid + half)(rng);
      }
    }
    double pos = 0, ori = 0;
    bool reached = false;
    for (int it = 0; it < options.iterations; ++it) {
      error_and_jacobian(model, data, target, q, e, &J, pos, ori);
      if (pos <= p_goal && ori <= o_goal) {
        reached = true;
        break;
      }
      // Damped least squares task step: J* = Jᵀ (J Jᵀ + λ² I)⁻¹.
      const Eigen::MatrixXd A = J * J.transpose() + options.damping * options.damping *
                                                        Eigen::MatrixXd::Identity(J.rows(), J.rows());
      dq.noalias() = J.transpose() * A.ldlt().solve(e);
      // Joint-limit gradient of Σ ((q − mid) / half)², projected on the exact null space.
      for (int i = 0; i < n; ++i) {
        const double mid = 0.5 * (ranges[i].lo + ranges[i].hi), half = 0.5 * (ranges[i].hi - ranges[i].lo);
        grad[i] = (q[i] - mid) / (half * half);
      }
      const Eigen::JacobiSVD<Eigen::MatrixXd> svd(J, Eigen::ComputeFullV);
      const Eigen::VectorXd& sv = svd.singularValues();
      int rank = 0;
      while (rank < sv.size() && sv[rank] > 1e-6 * std::max(1.0, sv[0])) ++rank;
      const Eigen::MatrixXd V_null = svd.matrixV().rightCols(n - rank);
      dq.noalias() -= options.limit_gain * (V_null * (V_null.transpose() * grad));
      // Keep steps small (the error is a local linearization).
      const double step = dq.cwiseAbs().maxCoeff();
      if (step > 0.3) dq *= 0.3 / step;
      q += dq;
      for (int i = 0; i < n; ++i) q[i] = std::clamp(q[i], ranges[i].lo, ranges[i].hi);
    }
    if (!reached) {
      error_and_jacobian(model, data, target, q, e, nullptr, pos, ori);
      reached = pos <= p_goal && ori <= o_goal;
    }
    if (pos < result.best_position_error ||
        (pos == result.best_position_error && ori < result.best_orientation_error)) {
      result.best_position_error = pos;
      result.best_orientation_error = ori;
    }
    if (!reached) continue;
    ++result.converged;
    bool distinct = true;
    for (const auto& s : result.solutions) distinct = distinct && (s - q).norm() >= options.min_separation;
    if (!distinct) continue;
    if (checker && checker->clearance(q) < valid_threshold) {
      if (result.in_collision++ == 0) result.collision = checker->closest_pair(q);
      continue;
    }
    result.solutions.push_back(q);
  }
  return result;
}

}  // namespace nullspace
