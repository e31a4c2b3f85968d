#include "nullspace/world/bullet_robot.hpp"

#include <Eigen/Eigenvalues>

namespace nullspace::detail {

btMatrix3x3 to_bt(const Eigen::Matrix3d& R) {
  return {R(0, 0), R(0, 1), R(0, 2), R(1, 0), R(1, 1), R(1, 2), R(2, 0), R(2, 1), R(2, 2)};
}

btTransform to_bt(const Transform& X) {
  return btTransform(to_bt(X.R), to_bt(X.p));
}

Transform from_bt(const btTransform& X) {
  Transform out;
  const btMatrix3x3& B = X.getBasis();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) out.R(r, c) = B[r][c];
  }
  out.p = from_bt(X.getOrigin());
  return out;
}

namespace {

// A mesh hull for Bullet: its support points come from the hull's vertex graph by a hill climb
// that starts where the last one ended (GJK's directions change little between its iterations
// and between steps), instead of btConvexHullShape's scan of every vertex. Bullet's convex–convex
// algorithm (GJK, EPA) and the simulation's own distance queries use it through the virtual
// support function every custom convex shape has. One simulation owns its shapes, so the warm
// start is never shared between threads.
class HullShape final : public btConvexInternalAabbCachingShape {
 public:
  explicit HullShape(std::shared_ptr<const ConvexHull> hull) : hull_(std::move(hull)) {
    m_shapeType = CUSTOM_CONVEX_SHAPE_TYPE;
    setMargin(0.0);
    recalcLocalAabb();
  }
  btVector3 localGetSupportingVertexWithoutMargin(const btVector3& v) const override {
    return to_bt(hull_->support(from_bt(v), start_));
  }
  void batchedUnitVectorGetSupportingVertexWithoutMargin(const btVector3* v, btVector3* out,
                                                         int n) const override {
    for (int i = 0; i < n; ++i) out[i] = localGetSupportingVertexWithoutMargin(v[i]);
  }
  void calculateLocalInertia(btScalar mass, btVector3& inertia) const override {
    // The box of the local bounds (Bullet's own choice for convex shapes); the multibody's
    // inertias come from the URDF, not from here.
    btTransform identity;
    identity.setIdentity();
    btVector3 lo, hi;
    getAabb(identity, lo, hi);
    const btVector3 e = hi - lo;
    inertia = mass / 12.0 *
              btVector3(e.y() * e.y() + e.z() * e.z(), e.x() * e.x() + e.z() * e.z(),
                        e.x() * e.x() + e.y() * e.y());
  }
  const char* getName() const override { return "nullspace::HullShape"; }
  int getNumPreferredPenetrationDirections() const override { return 0; }
  void getPreferredPenetrationDirection(int, btVector3&) const override {}

 private:
  std::shared_ptr<const ConvexHull> hull_;
  mutable int start_ = 0;
};

constexpr double kMinMass = 1e-6;      // kg, for massless bodies (Bullet needs a positive mass)
constexpr double kMinInertia = 1e-10;  // kg m², for bodies with a zero principal moment

struct LinkFrame {
  double mass;
  Eigen::Vector3d principal;  // principal moments
  Transform X_BL;             // link (COM, principal axes) frame in the body frame
};

LinkFrame link_frame(const spatial::Inertia& in) {
  LinkFrame f;
  f.mass = std::max(in.m, kMinMass);
  const Eigen::Vector3d c = in.m > 0.0 ? Eigen::Vector3d(in.h / in.m) : Eigen::Vector3d::Zero();
  const Eigen::Matrix3d I_c =
      in.I - in.m * (c.squaredNorm() * Eigen::Matrix3d::Identity() - c * c.transpose());
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(0.5 * (I_c + I_c.transpose()));
  Eigen::Matrix3d V = eig.eigenvectors();
  if (V.determinant() < 0.0) V.col(2) = -V.col(2);
  f.principal = eig.eigenvalues().cwiseMax(kMinInertia);
  f.X_BL = Transform(V, c);
  return f;
}

btQuaternion quaternion(const Eigen::Matrix3d& R) {
  btQuaternion q;
  to_bt(R).getRotation(q);
  return q;
}

}  // namespace

BulletRobot::BulletRobot(const RobotModel& model, btMultiBodyDynamicsWorld& world)
    : model_(model), world_(world) {
  const int nb = model.num_bodies();
  const int n = model.dof();
  std::vector<LinkFrame> frames(nb);
  for (int b = 1; b < nb; ++b) frames[b] = link_frame(model.bodies()[b].inertia);
  frames[0] = LinkFrame{1.0, Eigen::Vector3d::Ones(), Transform{}};
  X_LB_.resize(nb);
  for (int b = 0; b < nb; ++b) X_LB_[b] = frames[b].X_BL.inverse();

  body_ = std::make_unique<btMultiBody>(n, frames[0].mass, to_bt(frames[0].principal), true, false);
  body_->setBaseWorldTransform(to_bt(model.root_pose()));
  for (int b = 1; b < nb; ++b) {
    const Body& body = model.bodies()[b];
    const LinkFrame& L = frames[b];
    const LinkFrame& P = frames[body.parent];
    const Eigen::Matrix3d& V = L.X_BL.R;
    const Eigen::Matrix3d& Vp = P.X_BL.R;
    const Eigen::Matrix3d R_LpL = Vp.transpose() * body.X_PJ.R * V;
    const btQuaternion rot_parent_to_this = quaternion(R_LpL.transpose());
    const Eigen::Vector3d axis = V.transpose() * body.axis;
    const Eigen::Vector3d parent_com_to_pivot = Vp.transpose() * (body.X_PJ.p - P.X_BL.p);
    const Eigen::Vector3d pivot_to_com = V.transpose() * L.X_BL.p;
    if (model.joints()[b - 1].type == JointType::Prismatic) {
      body_->setupPrismatic(b - 1, L.mass, to_bt(L.principal), body.parent - 1, rot_parent_to_this,
                            to_bt(axis), to_bt(parent_com_to_pivot), to_bt(pivot_to_com), true);
    } else {
      body_->setupRevolute(b - 1, L.mass, to_bt(L.principal), body.parent - 1, rot_parent_to_this,
                           to_bt(axis), to_bt(parent_com_to_pivot), to_bt(pivot_to_com), true);
    }
  }
  body_->finalizeMultiDof();
  body_->setLinearDamping(0.0);
  body_->setAngularDamping(0.0);
  body_->setUseGyroTerm(true);
  body_->setMaxAppliedImpulse(1e30);
  body_->setMaxCoordinateVelocity(1e30);
  body_->setCanSleep(false);
  body_->setHasSelfCollision(false);  // self-contacts are monitored, not resolved
  world.addMultiBody(body_.get());

  // Colliders: one compound per body, children in the Bullet link frame.
  colliders_.resize(nb);
  collider_shapes_.resize(nb);
  const auto& shapes = model.collision_shapes();
  for (int b = 0; b < nb; ++b) {
    std::vector<int> mine;
    for (int s = 0; s < static_cast<int>(shapes.size()); ++s) {
      if (shapes[s].body == b) mine.push_back(s);
    }
    if (mine.empty()) continue;
    auto compound = std::make_unique<btCompoundShape>(true, static_cast<int>(mine.size()));
    for (int s : mine) {
      const CollisionShape& cs = shapes[s];
      std::unique_ptr<btCollisionShape> child;
      switch (cs.type) {
        case CollisionShape::Type::Sphere:
          child = std::make_unique<btSphereShape>(cs.radius);
          break;
        case CollisionShape::Type::Capsule:
          child = std::make_unique<btCapsuleShapeZ>(cs.radius, cs.length);
          break;
        case CollisionShape::Type::Box:
          child = std::make_unique<btBoxShape>(to_bt(cs.half_extents));
          child->setMargin(0.0);
          break;
        case CollisionShape::Type::Hull: {
          child = std::make_unique<HullShape>(cs.hull);
          break;
        }
      }
      compound->addChildShape(to_bt(X_LB_[b] * cs.X_BS), child.get());
      shapes_.push_back(std::move(child));
    }
    auto collider = std::make_unique<btMultiBodyLinkCollider>(body_.get(), b - 1);
    collider->setCollisionShape(compound.get());
    collider->setFriction(0.5);
    collider->setRestitution(0.0);
    world.addCollisionObject(collider.get(), kRobotGroup, kObstacleGroup);
    if (b == 0) {
      body_->setBaseCollider(collider.get());
    } else {
      body_->getLink(b - 1).m_collider = collider.get();
    }
    shapes_.push_back(std::move(compound));
    colliders_[b] = std::move(collider);
    collider_shapes_[b] = std::move(mine);
  }

  limits_.resize(n);
  limit_active_.assign(n, false);
  for (int i = 0; i < n; ++i) {
    const Joint& j = model.joints()[i];
    if (j.bounded())
      limits_[i] = std::make_unique<btMultiBodyJointLimitConstraint>(body_.get(), i, j.lower, j.upper);
  }
  world_to_local_.resize(body_->getNumLinks() + 1);
  local_origin_.resize(body_->getNumLinks() + 1);
  enable_limits(true);
  update_colliders();
}

BulletRobot::~BulletRobot() {
  enable_limits(false);
  for (auto& c : colliders_) {
    if (c) world_.removeCollisionObject(c.get());
  }
  world_.removeMultiBody(body_.get());
}

void BulletRobot::set_limit_active(int joint, bool on) {
  if (!limits_[joint] || limit_active_[joint] == on) return;
  if (on) {
    world_.addMultiBodyConstraint(limits_[joint].get());
  } else {
    world_.removeMultiBodyConstraint(limits_[joint].get());
  }
  limit_active_[joint] = on;
}

void BulletRobot::enable_limits(bool on) {
  limits_on_ = on;
  for (int i = 0; i < model_.dof(); ++i) set_limit_active(i, on);
}

void BulletRobot::update_active_limits(const Eigen::VectorXd& q, const Eigen::VectorXd& qd, double dt) {
  if (!limits_on_) return;
  constexpr double kMargin = 0.05;  // rad or m
  for (int i = 0; i < model_.dof(); ++i) {
    const Joint& j = model_.joints()[i];
    const double reach = std::max(kMargin, 10.0 * std::abs(qd[i]) * dt);
    set_limit_active(i, q[i] - j.lower < reach || j.upper - q[i] < reach);
  }
}

void BulletRobot::set_state(const Eigen::VectorXd& q, const Eigen::VectorXd& qd) {
  for (int i = 0; i < model_.dof(); ++i) {
    body_->setJointPos(i, q[i]);
    body_->setJointVel(i, qd[i]);
  }
  update_colliders();
}

void BulletRobot::get_state(Eigen::VectorXd& q, Eigen::VectorXd& qd) const {
  for (int i = 0; i < model_.dof(); ++i) {
    q[i] = body_->getJointPos(i);
    qd[i] = body_->getJointVel(i);
  }
}

void BulletRobot::update_colliders() {
  body_->updateCollisionObjectWorldTransforms(world_to_local_, local_origin_);
}

}  // namespace nullspace::detail
