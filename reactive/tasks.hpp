// The tasks of the kinematic controller. Each computes its rows (J, ẋ_desired) from the robot
// state and a reference and appends them to a TaskStack with an activation. All buffers are
// sized in the constructors; update() and add_to() never allocate or throw.
#pragma once

#include <Eigen/Core>
#include <array>
#include <span>
#include <vector>

#include "nullspace/models/robot_data.hpp"
#include "nullspace/models/robot_model.hpp"
#include "nullspace/models/spatial.hpp"
#include "nullspace/models/types.hpp"
#include "nullspace/reactive/activation.hpp"
#include "nullspace/reactive/task_stack.hpp"

namespace nullspace::reactive {

/// Controlled components of the operational point: x, y, z, rx, ry, rz, in the task frame.
using AxesMask = std::array<bool, 6>;
inline constexpr AxesMask kAllAxes = {true, true, true, true, true, true};

struct PoseTaskOptions {
  int frame = -1;                                 // frame (URDF link); −1: the model's default tip
  Eigen::Vector3d p_F = Eigen::Vector3d::Zero();  // operational point in that frame (tool), m
  AxesMask axes = kAllAxes;                       // components controlled, task-frame axes
  double kp_position = 5.0;                       // K_p, 1/s
  double kp_orientation = 5.0;                    // K_o, 1/s
};

/// The reference of the operational point at one instant.
struct PoseReference {
  Transform X_WD;                                      // desired pose, world
  Vector6d V_WD = Vector6d::Zero();                    // desired [ṗ; ω], world, m/s and rad/s
  Eigen::Matrix3d R_WT = Eigen::Matrix3d::Identity();  // task frame: the axes of the mask
};

/// Operational-point pose task in a (possibly moving) task frame T (the lecture's functional
/// redundancy): with R̃ = diag(R_WT, R_WT) and S the rows of the selected axes,
///   J = S R̃ᵀ J_W,   ẋ_c = S R̃ᵀ [ṗ_d + K_p e_p; ω_d + K_o e_o],
/// e_p = p_d − p, e_o the angle-axis vector of R_d Rᵀ (world).
class PoseTask {
 public:
  /// Throws std::invalid_argument if the frame does not exist or no axis is selected.
  PoseTask(const RobotModel& model, const PoseTaskOptions& options);

  const PoseTaskOptions& options() const { return options_; }
  int frame() const { return frame_; }
  int rows() const { return m_; }

  /// Computes the rows at the state of data (forward_kinematics done).
  void update(const RobotModel& model, const RobotData& data, const PoseReference& reference);
  /// Appends the rows to the stack; returns the task index or −1 if the stack is full.
  int add_to(TaskStack& stack, int level, double activation = 1.0, double priority_weight = 1.0,
             double alpha = 1.0) const;

  const Matrix6Xd& jacobian_world() const { return J_W_; }  // 6 × n, reference point p
  const Eigen::MatrixXd& row_map() const { return T_; }     // S R̃ᵀ, rows × 6
  const Eigen::MatrixXd& jacobian() const { return J_; }    // rows × n
  const Eigen::VectorXd& velocity() const { return xd_; }   // ẋ_c, rows
  const Vector6d& error_world() const { return e_W_; }      // [e_p; e_o], world
  const Eigen::VectorXd& error() const { return e_T_; }     // selected components, task frame
  const Transform& pose() const { return X_WP_; }           // current operational-point pose

 private:
  PoseTaskOptions options_;
  int frame_ = -1;
  int m_ = 0;
  std::array<int, 6> axes_{};
  Matrix6Xd J_W_;
  Eigen::MatrixXd T_, J_;
  Eigen::VectorXd xd_, e_T_;
  Vector6d e_W_ = Vector6d::Zero();
  Transform X_WP_;
};

/// Centre-of-mass task (stability): J = S J_com, ẋ = S (ċ_d + K (c_d − c)); S selects world x,y,z.
class ComTask {
 public:
  ComTask(const RobotModel& model, std::array<bool, 3> axes = {true, true, false}, double gain = 5.0);
  int rows() const { return m_; }
  /// Runs center_of_mass on data (forward_kinematics done).
  void update(const RobotModel& model, RobotData& data, const Eigen::Vector3d& c_desired,
              const Eigen::Vector3d& cd_desired = Eigen::Vector3d::Zero());
  int add_to(TaskStack& stack, int level, double activation = 1.0, double priority_weight = 1.0,
             double alpha = 1.0) const;
  const Eigen::MatrixXd& jacobian() const { return J_; }
  const Eigen::VectorXd& velocity() const { return xd_; }
  const Eigen::Vector3d& com() const { return c_; }

 private:
  std::array<int, 3> axes_{};
  int m_ = 0;
  double gain_ = 5.0;
  Matrix3Xd Jc_;
  Eigen::MatrixXd J_;
  Eigen::VectorXd xd_;
  Eigen::Vector3d c_ = Eigen::Vector3d::Zero();
};

/// Joint posture task: J = I, ẋ = q̇_d + K (q_d − q).
class PostureTask {
 public:
  PostureTask(const RobotModel& model, double gain = 2.0);
  /// A fixed posture (q̇_d = 0).
  void update(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& q_desired);
  /// A moving posture with its velocity feed-forward q̇_d.
  void update(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& q_desired,
              const Eigen::Ref<const Eigen::VectorXd>& qd_desired);
  int add_to(TaskStack& stack, int level, double activation = 1.0, double priority_weight = 1.0,
             double alpha = 1.0) const;
  const Eigen::VectorXd& velocity() const { return xd_; }

 private:
  double gain_;
  Eigen::VectorXd xd_;
};

/// How an obstacle task constrains its critical point.
enum class ObstacleRows {
  Point,   // 3 rows: the point's velocity J_o q̇ = v n_o (the lecture's exact solution)
  Normal,  // 1 row: its velocity along the normal J_do q̇ = v, J_do = n_oᵀ J_o (redefined space)
};

/// One evaluated proximity pair.
struct ObstaclePoint {
  int source = -1;  // index in the input list
  int body = 0;
  double distance = 0.0;                              // m
  double activation = 0.0;                            // λ(d)
  double speed = 0.0;                                 // v(d) + the obstacle's approach speed, m/s
  double obstacle_rate = 0.0;                         // n_oᵀ v_obstacle, m/s: ḋ = J_do q̇ − this
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  // from the obstacle to the robot
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();      // the robot's critical point
  ActivationParams shape;                             // d_o, d_m and speeds this pair was evaluated with
};

/// The obstacle tasks, one per proximity pair.
class ObstacleTasks {
 public:
  ObstacleTasks(const RobotModel& model, int max_pairs);

  int max_pairs() const { return static_cast<int>(points_.size()); }
  /// Evaluates the pairs (forward_kinematics done): keeps the max_pairs closest, computes λ, v,
  /// J_o (3 × n, linear rows of the point Jacobian) and J_do = n_oᵀ J_o. Returns how many are
  /// active (λ > 0). Pairs on the fixed root body get a zero Jacobian. A pair whose obstacle
  /// index has an entry in per_obstacle takes its λ and v from that entry, the others from params.
  int update(const RobotModel& model, const RobotData& data, std::span<const ProximityPair> pairs,
             const ActivationParams& params, std::span<const ActivationParams> per_obstacle = {});
  int size() const { return count_; }
  int active() const { return active_; }
  int dropped() const { return dropped_; }
  double min_distance() const { return min_distance_; }
  /// True when point i's obstacle approaches it faster than kEvadeApproachRate along its normal
  /// (n_oᵀ v_obstacle).
  bool approaches(int i) const { return points_[i].obstacle_rate > kEvadeApproachRate; }
  /// True when an active pair's obstacle approaches(): what keeps an evasive stop evading (the
  /// controllers' step 2).
  bool obstacle_approaches() const;
  static constexpr double kEvadeApproachRate = 1e-3;  // m/s
  const ObstaclePoint& point(int i) const { return points_[i]; }
  Eigen::Block<const Eigen::MatrixXd> point_jacobian(int i) const { return Jo_.middleRows(3 * i, 3); }
  Eigen::Block<const Eigen::MatrixXd, 1, Eigen::Dynamic, false> normal_jacobian(int i) const {
    return Jd_.row(i);
  }

  /// Appends one task per active pair (3 or 1 rows); returns the number appended.
  int add_to(TaskStack& stack, ObstacleRows rows, int level, double priority_weight = 1.0,
             double alpha = 1.0) const;

 private:
  std::vector<ObstaclePoint> points_;
  std::vector<int> order_;
  Eigen::MatrixXd Jo_, Jd_;
  Matrix6Xd J6_;
  int count_ = 0, active_ = 0, dropped_ = 0;
  double min_distance_ = 0.0;
};

}  // namespace nullspace::reactive
