// A RobotModel as a Bullet btMultiBody (internal to world/; includes Bullet headers).
//
// Bullet wants each link frame at the link's centre of mass, along the principal axes of its
// inertia (its inertia is a diagonal). Body i of the model (moved by joint i − 1) becomes
// Bullet link i − 1 with frame L_i = B_i · (V_i, c_i), where c_i is the body's centre of mass
// and V_i the eigenvectors of its inertia about c_i (a proper rotation). With the joint frame
// B_i: R_{L_p L_i}(q) = V_pᵀ R_PJ V_i · Rot(V_iᵀ a, q), which is Bullet's convention
// (rotParentToThis = (V_pᵀ R_PJ V_i)ᵀ, axis V_iᵀ a in the link frame). The pivot is B_i's
// origin: V_pᵀ (p_PJ − c_p) from the parent COM in L_p, and V_iᵀ c_i from it to the link COM
// in L_i. The base keeps the root body frame (fixed base: its inertia does not matter).
#pragma once

#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>
#include <BulletDynamics/Featherstone/btMultiBodyJointLimitConstraint.h>
#include <BulletDynamics/Featherstone/btMultiBodyLinkCollider.h>
#include <btBulletDynamicsCommon.h>

#include <memory>
#include <vector>

#include "nullspace/models/robot_model.hpp"

namespace nullspace::detail {

inline btVector3 to_bt(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }
inline Eigen::Vector3d from_bt(const btVector3& v) { return {v.x(), v.y(), v.z()}; }
btMatrix3x3 to_bt(const Eigen::Matrix3d& R);
btTransform to_bt(const Transform& X);
Transform from_bt(const btTransform& X);

/// Collision filter groups of the simulated world.
constexpr int kRobotGroup = 1 << 6;
constexpr int kObstacleGroup = 1 << 7;

class BulletRobot {
 public:
  /// Builds the multibody and its colliders and adds them to world.
  BulletRobot(const RobotModel& model, btMultiBodyDynamicsWorld& world);
  ~BulletRobot();
  BulletRobot(const BulletRobot&) = delete;
  BulletRobot& operator=(const BulletRobot&) = delete;

  btMultiBody& multibody() { return *body_; }
  const btMultiBody& multibody() const { return *body_; }
  /// Collider of model body b (nullptr if the body has no collision shapes).
  btMultiBodyLinkCollider* collider(int b) const { return colliders_[b].get(); }
  /// For each child of a collider's compound shape: the model collision shape index.
  const std::vector<int>& collider_shapes(int b) const { return collider_shapes_[b]; }
  /// Pose of the model's body frame B_b in Bullet's link frame L_b.
  const Transform& X_LB(int b) const { return X_LB_[b]; }

  void set_state(const Eigen::VectorXd& q, const Eigen::VectorXd& qd);
  void get_state(Eigen::VectorXd& q, Eigen::VectorXd& qd) const;
  /// Joint limit constraints on or off (off for the dynamics agreement tests).
  void enable_limits(bool on);
  /// Keeps in the solver only the limit constraints of joints that may reach a limit within
  /// the next steps (within max(margin, 10·|q̇|·dt) of it): a constraint far from its limit
  /// exerts nothing but costs solver rows.
  void update_active_limits(const Eigen::VectorXd& q, const Eigen::VectorXd& qd, double dt);
  /// Writes the collider transforms after the joint state was set by hand.
  void update_colliders();

 private:
  const RobotModel& model_;
  btMultiBodyDynamicsWorld& world_;
  std::unique_ptr<btMultiBody> body_;
  std::vector<std::unique_ptr<btMultiBodyLinkCollider>> colliders_;  // per model body
  std::vector<std::vector<int>> collider_shapes_;
  std::vector<std::unique_ptr<btCollisionShape>> shapes_;  // children and compounds
  std::vector<std::unique_ptr<btMultiBodyJointLimitConstraint>> limits_;
  std::vector<Transform> X_LB_;
  std::vector<bool> limit_active_;
  bool limits_on_ = false;
  btAlignedObjectArray<btQuaternion> world_to_local_;  // update_colliders scratch
  btAlignedObjectArray<btVector3> local_origin_;
  void set_limit_active(int joint, bool on);
};

}  // namespace nullspace::detail
