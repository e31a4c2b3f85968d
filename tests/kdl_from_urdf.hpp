// Builds Orocos KDL trees and chains straight from a urdfdom model, independently of our
// loader, for the KDL cross-check test and the benchmark: one KDL segment per URDF link (the
// root link is the tree root), its joint at the joint origin frame and its inertia from the
// URDF <inertial>.
#pragma once

#include <urdf_parser/urdf_parser.h>
#include <Eigen/Core>
#include <kdl/chain.hpp>
#include <kdl/jntarray.hpp>
#include <kdl/tree.hpp>
#include <map>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "nullspace/models/robot_model.hpp"

namespace nullspace::test::kdl {

inline KDL::Vector to_kdl(const urdf::Vector3& v) {
  return KDL::Vector(v.x, v.y, v.z);
}

inline KDL::Frame to_kdl(const urdf::Pose& pose) {
  double x = 0, y = 0, z = 0, w = 1;
  pose.rotation.getQuaternion(x, y, z, w);
  return KDL::Frame(KDL::Rotation::Quaternion(x, y, z, w), to_kdl(pose.position));
}

inline Eigen::Matrix3d to_eigen(const KDL::Rotation& R) {
  Eigen::Matrix3d M;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) M(r, c) = R(r, c);
  }
  return M;
}

inline Eigen::Vector3d to_eigen(const KDL::Vector& v) {
  return {v.x(), v.y(), v.z()};
}

// The joint of the segment for a URDF link, placed at the joint origin frame F (in the
// parent link frame): KDL's segment pose is joint.pose(q) · F, so the joint's origin is F's
// origin and its axis is the URDF axis (given in the child frame) rotated into the parent.
inline KDL::Joint make_joint(const urdf::Joint& j) {
  const KDL::Frame F = to_kdl(j.parent_to_joint_origin_transform);
  KDL::Vector axis = to_kdl(j.axis);
  axis.Normalize();
  switch (j.type) {
    case urdf::Joint::REVOLUTE:
    case urdf::Joint::CONTINUOUS:
      return KDL::Joint(j.name, F.p, F.M * axis, KDL::Joint::RotAxis);
    case urdf::Joint::PRISMATIC:
      return KDL::Joint(j.name, F.p, F.M * axis, KDL::Joint::TransAxis);
    case urdf::Joint::FIXED:
      return KDL::Joint(j.name, KDL::Joint::Fixed);
    default:
      throw std::runtime_error("joint '" + j.name + "': type not handled by the KDL cross-check");
  }
}

// KDL's RigidBodyInertia(m, c, I_c) takes the rotational inertia about the centre of mass in
// the segment (link) frame; URDF gives it in the inertial frame, rotated by the inertial origin.
inline KDL::RigidBodyInertia make_inertia(const urdf::Link& link) {
  if (!link.inertial) return KDL::RigidBodyInertia::Zero();
  const urdf::Inertial& in = *link.inertial;
  const KDL::Frame X_LC = to_kdl(in.origin);
  // R I_C Rᵀ (KDL's RotationalInertia has no rotation of its own).
  Eigen::Matrix3d Ic;
  Ic << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
  const Eigen::Matrix3d R = to_eigen(X_LC.M);
  const Eigen::Matrix3d I_L = R * Ic * R.transpose();
  return KDL::RigidBodyInertia(
      in.mass, X_LC.p,
      KDL::RotationalInertia(I_L(0, 0), I_L(1, 1), I_L(2, 2), I_L(0, 1), I_L(0, 2), I_L(1, 2)));
}

inline void add_children(const urdf::Link& link, KDL::Tree& tree) {
  for (const auto& child : link.child_links) {
    const urdf::Joint& j = *child->parent_joint;
    const KDL::Segment segment(child->name, make_joint(j), to_kdl(j.parent_to_joint_origin_transform),
                               make_inertia(*child));
    if (!tree.addSegment(segment, link.name)) throw std::runtime_error("cannot add segment " + child->name);
    add_children(*child, tree);
  }
}

inline KDL::Tree make_tree(const urdf::ModelInterface& urdf_model) {
  KDL::Tree tree(urdf_model.getRoot()->name);
  add_children(*urdf_model.getRoot(), tree);
  return tree;
}

inline bool moving(const KDL::Segment& s) {
  return s.getJoint().getType() != KDL::Joint::Fixed;
}

// For KDL index k of a chain, our index of the same joint (matched by name; −1 if unknown).
inline std::vector<int> chain_joint_map(const RobotModel& model, const KDL::Chain& chain) {
  std::vector<int> map;
  for (unsigned s = 0; s < chain.getNrOfSegments(); ++s) {
    const KDL::Joint& j = chain.getSegment(s).getJoint();
    if (j.getType() == KDL::Joint::Fixed) continue;
    map.push_back(model.joint_index(j.getName()));
  }
  return map;
}

inline std::vector<int> tree_joint_map(const RobotModel& model, const KDL::Tree& tree) {
  std::vector<int> map(tree.getNrOfJoints(), -1);
  for (const auto& [name, element] : tree.getSegments()) {
    const KDL::Segment& s = GetTreeElementSegment(element);
    if (!moving(s)) continue;
    map.at(GetTreeElementQNr(element)) = model.joint_index(s.getJoint().getName());
  }
  return map;
}

inline KDL::JntArray to_kdl(const Eigen::VectorXd& x, const std::vector<int>& map) {
  KDL::JntArray a(static_cast<unsigned>(map.size()));
  for (std::size_t k = 0; k < map.size(); ++k) a(k) = x[map[k]];
  return a;
}

// The chain from the root to tip with the inertia of every branch that hangs rigidly off a
// chain segment (fixed joints only, such as gripper fingers beside the tool frame) lumped into
// that segment, so the chain carries all the moving mass. Returns false if a branch with a
// moving joint hangs below a moving chain joint (a tree such as the dual arm): no chain has
// the whole tree's dynamics then.
inline bool lumped_chain(const KDL::Tree& tree, const std::string& tip, KDL::Chain& out) {
  KDL::Chain chain;
  if (!tree.getChain(GetTreeElementSegment(tree.getRootSegment()->second).getName(), tip, chain))
    return false;
  std::set<std::string> on_chain;
  for (unsigned s = 0; s < chain.getNrOfSegments(); ++s) on_chain.insert(chain.getSegment(s).getName());
  const auto& segments = tree.getSegments();
  std::map<std::string, KDL::RigidBodyInertia> extra;
  bool below_moving = false;  // walking the chain from the root: a moving joint seen yet
  std::set<std::string> moving_from;
  for (unsigned s = 0; s < chain.getNrOfSegments(); ++s) {
    if (moving(chain.getSegment(s))) below_moving = true;
    if (below_moving) moving_from.insert(chain.getSegment(s).getName());
  }
  for (const auto& [name, element] : segments) {
    if (on_chain.count(name) || name == tree.getRootSegment()->first) continue;
    // Walk up to the chain (or the root), composing the fixed placements.
    KDL::Frame X = KDL::Frame::Identity();  // branch segment in the frame of `up`
    bool has_moving = false;
    auto it = segments.find(name);
    std::string up = name;
    while (!on_chain.count(up) && up != tree.getRootSegment()->first) {
      const KDL::Segment& s = GetTreeElementSegment(it->second);
      has_moving = has_moving || moving(s);
      X = s.pose(0.0) * X;
      it = GetTreeElementParent(it->second);
      up = it->first;
    }
    if (!moving_from.count(up)) continue;  // hangs off the fixed base: no effect on dynamics
    if (has_moving) return false;
    const KDL::RigidBodyInertia I = X * GetTreeElementSegment(segments.find(name)->second).getInertia();
    extra[up] = extra.count(up) ? extra[up] + I : I;
  }
  out = KDL::Chain();
  for (unsigned s = 0; s < chain.getNrOfSegments(); ++s) {
    const KDL::Segment& seg = chain.getSegment(s);
    const auto e = extra.find(seg.getName());
    out.addSegment(e == extra.end() ? seg
                                    : KDL::Segment(seg.getName(), seg.getJoint(), seg.getFrameToTip(),
                                                   seg.getInertia() + e->second));
  }
  return true;
}

}  // namespace nullspace::test::kdl
