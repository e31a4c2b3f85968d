#include "nullspace/models/robot_model.hpp"

#include <algorithm>
#include <cmath>

namespace nullspace {

std::string_view to_string(JointType type) {
  switch (type) {
    case JointType::Revolute:
      return "revolute";
    case JointType::Continuous:
      return "continuous";
    case JointType::Prismatic:
      return "prismatic";
  }
  return "?";
}

double bounding_radius(const CollisionShape& shape) {
  switch (shape.type) {
    case CollisionShape::Type::Sphere:
      return shape.radius;
    case CollisionShape::Type::Capsule:
      return shape.radius + 0.5 * shape.length;
    case CollisionShape::Type::Box:
      return shape.half_extents.norm();
    case CollisionShape::Type::Hull:
      return shape.hull->radius;
  }
  return 0.0;
}

std::string_view to_string(CollisionShape::Type type) {
  switch (type) {
    case CollisionShape::Type::Sphere:
      return "sphere";
    case CollisionShape::Type::Capsule:
      return "capsule";
    case CollisionShape::Type::Box:
      return "box";
    case CollisionShape::Type::Hull:
      return "hull";
  }
  return "?";
}

namespace {
// Fills Body::R_perm, R_sign and the residual (see Body), snapping X_PJ.R when it is a signed
// permutation to rounding.
void classify_joint_rotation(Body& b) {
  // Rotation entries within 1e-10 of 0 or ±1 are snapped to a quarter turn: the URDF convention
  // of π/2 written to 11 digits (1.57079632679, 4.9e-12 rad short) is meant as a quarter turn,
  // and the change is far below anything a joint frame can mean physically.
  constexpr double kSnap = 1e-10;
  b.R_perm = {-1, -1, -1};
  b.R_residuals = 0;
  Eigen::Matrix3d& R = b.X_PJ.R;
  std::array<int, 3> perm{-1, -1, -1};
  for (int c = 0; c < 3; ++c) {
    int best = 0;
    for (int r = 1; r < 3; ++r) {
      if (std::abs(R(r, c)) > std::abs(R(best, c))) best = r;
    }
    if (std::abs(R(best, c)) <= 0.5) return;
    perm[c] = best;
  }
  if (perm[0] == perm[1] || perm[0] == perm[2] || perm[1] == perm[2]) return;
  std::array<double, 3> sign;
  for (int c = 0; c < 3; ++c) sign[c] = R(perm[c], c) > 0 ? 1.0 : -1.0;
  bool quarter_turns = true;
  for (int c = 0; c < 3; ++c) {
    for (int r = 0; r < 3; ++r) {
      const double exact = r == perm[c] ? sign[c] : 0.0;
      quarter_turns = quarter_turns && std::abs(R(r, c) - exact) <= kSnap;
    }
  }
  if (quarter_turns) {
    R.setZero();
    for (int c = 0; c < 3; ++c) R(perm[c], c) = sign[c];
  }
  // E = Pᵀ X_PJ.R − 1, entry (a, c) = sign[a] · R(perm[a], c) − δ_ac (exact).
  int count = 0;
  for (int a = 0; a < 3; ++a) {
    for (int c = 0; c < 3; ++c) {
      const double e = sign[a] * R(perm[a], c) - (a == c ? 1.0 : 0.0);
      if (e == 0.0) continue;
      if (count == 4) return;
      b.R_residual_row[count] = a;
      b.R_residual_col[count] = c;
      b.R_residual[count] = e;
      ++count;
    }
  }
  b.R_perm = perm;
  b.R_sign = sign;
  b.R_residuals = count;
}
}  // namespace

void RobotModel::finalize() {
  const int nb = num_bodies();
  children_.assign(nb, {});
  support_.assign(nb, {});
  total_mass_ = 0.0;
  for (int i = 0; i < nb; ++i) {
    Body& b = bodies_[i];
    total_mass_ += b.inertia.m;
    if (i > 0) {
      children_[b.parent].push_back(i);
      for (int k = i; k > 0; k = bodies_[k].parent) support_[i].push_back(k);
    }
    b.axis_index = -1;
    for (int a = 0; a < 3; ++a) {
      if (std::abs(std::abs(b.axis[a]) - 1.0) < 1e-12) {
        b.axis_index = a;
        b.axis_sign = b.axis[a] > 0 ? 1.0 : -1.0;
        b.axis = Eigen::Vector3d::Unit(a) * b.axis_sign;
      }
    }
    classify_joint_rotation(b);
  }
  const int n = dof();
  lower_.resize(n);
  upper_.resize(n);
  velocity_.resize(n);
  effort_.resize(n);
  for (int i = 0; i < n; ++i) {
    lower_[i] = joints_[i].lower;
    upper_[i] = joints_[i].upper;
    velocity_[i] = joints_[i].velocity;
    effort_[i] = joints_[i].effort;
  }
}

int RobotModel::frame_index(std::string_view link) const {
  for (std::size_t i = 0; i < frames_.size(); ++i) {
    if (frames_[i].name == link) return static_cast<int>(i);
  }
  return -1;
}

int RobotModel::joint_index(std::string_view joint) const {
  for (std::size_t i = 0; i < joints_.size(); ++i) {
    if (joints_[i].name == joint) return static_cast<int>(i);
  }
  return -1;
}

bool RobotModel::is_ancestor(int a, int b) const {
  for (int k = b; k >= 0; k = bodies_[k].parent) {
    if (k == a) return true;
  }
  return false;
}

int RobotModel::default_tip_frame() const {
  if (dof() == 0) return -1;
  int leaf = -1;
  for (int i = 1; i < num_bodies(); ++i) {
    if (children_[i].empty()) {
      if (leaf >= 0) return -1;  // several actuated leaves: a tree
      leaf = i;
    }
  }
  // Among the leaf links fixed to the leaf body, the one farthest down the fixed chain; the
  // body's own link when that is ambiguous (a hand with fingers and a grasp point).
  auto depth = [&](int f) {
    int d = 0;
    for (int k = frames_[f].parent; k >= 0 && frames_[k].body == leaf; k = frames_[k].parent) ++d;
    return d;
  };
  std::vector<bool> has_child(frames_.size(), false);
  for (const Frame& f : frames_) {
    if (f.parent >= 0) has_child[f.parent] = true;
  }
  int best = -1;
  int best_depth = -1;
  bool tie = false;
  for (int f = 0; f < static_cast<int>(frames_.size()); ++f) {
    if (frames_[f].body != leaf || has_child[f]) continue;
    const int d = depth(f);
    if (d > best_depth) {
      best_depth = d;
      best = f;
      tie = false;
    } else if (d == best_depth) {
      tie = true;
    }
  }
  if (tie) return frame_index(bodies_[leaf].name);
  return best;
}

RobotModel RobotModel::with_scaled_inertia(double factor) const {
  RobotModel copy = *this;
  for (Body& b : copy.bodies_) {
    b.inertia.m *= factor;
    b.inertia.h *= factor;
    b.inertia.I *= factor;
  }
  copy.finalize();
  return copy;
}

RobotModel RobotModel::with_point_mass(int body, double mass, const Eigen::Vector3d& c) const {
  RobotModel copy = *this;
  copy.bodies_.at(static_cast<std::size_t>(body)).inertia +=
      spatial::Inertia::from_com(mass, c, Eigen::Matrix3d::Zero());
  copy.finalize();
  return copy;
}

RobotModel RobotModel::with_root_pose(const Transform& X_WR) const {
  RobotModel copy = *this;
  copy.X_WR_ = X_WR;
  return copy;
}

}  // namespace nullspace
