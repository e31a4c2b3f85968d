// Which robot body pairs self-collision checking can leave out, decided by sampling the way
// MoveIt's setup assistant builds its "collision matrix": a pair is left out when its bodies are
// parent and child (Adjacent), in contact at the reference configuration (Default), in contact in
// nearly every random configuration (Always), or never closer than a margin in any of them
// (Never). Every other pair stays checked. The result is written as an SRDF's <disable_collisions> elements,
// which a scene reads back with `robot.srdf`.
//
// "Never" is a sampled verdict, not a proof: a pair that touches only in a sliver of the joint
// space can be missed. Each pair's smallest sampled distance is kept so that a user can see how
// close a "never" pair came.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "nullspace/models/robot_model.hpp"

namespace nullspace {

enum class SelfPairVerdict { Adjacent, Default, Always, Never, Checked };

/// "adjacent", "default", "always", "never", "checked".
const char* to_string(SelfPairVerdict verdict);

struct SelfCollisionSampling {
  int samples = 10000;     // random configurations, uniform within the joint limits
  std::uint64_t seed = 1;  // same seed, same matrix
  /// A pair in contact in at least this fraction of the samples is "always" in contact.
  double always_fraction = 0.95;
  /// A pair is "never" in contact only when it stayed farther apart than this in every sample,
  /// m: a pair that came within a few millimetres of contact in random samples can likely touch
  /// (MoveIt's assistant asks for no contact only; this is stricter on purpose).
  double never_margin = 0.01;
};

struct SelfCollisionPair {
  int body1 = -1, body2 = -1;  // body indices, body1 < body2
  std::string link1, link2;    // their URDF links
  SelfPairVerdict verdict = SelfPairVerdict::Checked;
  int contacts = 0;  // samples in which the pair is in contact (signed distance <= 0)
  /// The smallest signed distance over the reference configuration and the samples, m
  /// (adjacent pairs are not sampled: +inf).
  double min_distance = 0.0;
};

struct SelfCollisionMatrix {
  SelfCollisionSampling sampling;
  /// Every pair of bodies that both have collision shapes, in body order.
  std::vector<SelfCollisionPair> pairs;
  /// The pairs with a verdict other than Checked, as link names.
  std::vector<std::pair<std::string, std::string>> disabled() const;
  int count(SelfPairVerdict verdict) const;
};

/// Samples the robot's self-collision matrix with its collision shapes (meshes as hulls, as
/// loaded). Joints without finite limits are sampled over [−π, π] (revolute) or [−1, 1] m, and
/// joints with one limit over 2π (or 2 m) from it.
SelfCollisionMatrix sample_self_collisions(const RobotModel& model,
                                           const SelfCollisionSampling& sampling = {});

/// An SRDF document (MoveIt's format) with one <disable_collisions> per disabled pair, its
/// reason "Adjacent", "Default", "Always" or "Never" (MoveIt's words), and the sampling in a comment.
std::string srdf_disable_collisions(const SelfCollisionMatrix& matrix, const std::string& robot_name);

}  // namespace nullspace
