#include "nullspace/world/self_collision_matrix.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>

#include "nullspace/models/srdf.hpp"
#include "nullspace/world/collision_checker.hpp"
#include "nullspace/world/collision_space.hpp"

namespace nullspace {

const char* to_string(SelfPairVerdict verdict) {
  switch (verdict) {
    case SelfPairVerdict::Adjacent:
      return "adjacent";
    case SelfPairVerdict::Default:
      return "default";
    case SelfPairVerdict::Always:
      return "always";
    case SelfPairVerdict::Never:
      return "never";
    case SelfPairVerdict::Checked:
      return "checked";
  }
  return "?";
}

std::vector<std::pair<std::string, std::string>> SelfCollisionMatrix::disabled() const {
  std::vector<std::pair<std::string, std::string>> out;
  for (const SelfCollisionPair& p : pairs) {
    if (p.verdict != SelfPairVerdict::Checked) out.emplace_back(p.link1, p.link2);
  }
  return out;
}

int SelfCollisionMatrix::count(SelfPairVerdict verdict) const {
  return static_cast<int>(std::count_if(pairs.begin(), pairs.end(),
                                        [&](const SelfCollisionPair& p) { return p.verdict == verdict; }));
}

SelfCollisionMatrix sample_self_collisions(const RobotModel& model, const SelfCollisionSampling& sampling) {
  if (sampling.samples < 1) throw std::invalid_argument("sample_self_collisions: samples must be >= 1");
  constexpr double kInf = std::numeric_limits<double>::infinity();
  SelfCollisionMatrix m;
  m.sampling = sampling;
  const CollisionSpace space(SceneWorld{}, CollisionSpace::Options{});
  CollisionCheckerOptions options;
  options.self_collision = false;  // the pairs are decided here
  CollisionChecker checker(model, space, options);

  std::vector<bool> has_shapes(model.num_bodies(), false);
  for (const CollisionShape& s : model.collision_shapes()) has_shapes[model.frames()[s.frame].body] = true;
  std::vector<int> sampled;  // indices into m.pairs of the pairs that are not adjacent
  for (int a = 0; a < model.num_bodies(); ++a) {
    if (!has_shapes[a]) continue;
    for (int b = a + 1; b < model.num_bodies(); ++b) {
      if (!has_shapes[b]) continue;
      SelfCollisionPair p;
      p.body1 = a;
      p.body2 = b;
      p.link1 = model.bodies()[a].name;
      p.link2 = model.bodies()[b].name;
      if (model.bodies()[b].parent == a || model.bodies()[a].parent == b) {
        p.verdict = SelfPairVerdict::Adjacent;
        p.min_distance = kInf;
      } else {
        sampled.push_back(static_cast<int>(m.pairs.size()));
      }
      m.pairs.push_back(p);
    }
  }

  // The reference configuration first (the collision checker's own rule for Default).
  checker.set_configuration(reference_configuration(model));
  std::vector<bool> at_reference(m.pairs.size(), false);
  for (int k : sampled) {
    SelfCollisionPair& p = m.pairs[k];
    p.min_distance = checker.body_distance(p.body1, p.body2);
    at_reference[k] = p.min_distance <= 1e-6;
  }
  // Uniform samples within the limits, from 53 bits of a 64-bit Mersenne twister (the same
  // numbers on every platform, unlike std::uniform_real_distribution).
  std::mt19937_64 rng(sampling.seed);
  const auto unit = [&rng] { return static_cast<double>(rng() >> 11) * 0x1.0p-53; };
  const int n = model.dof();
  Eigen::VectorXd q(n);
  for (int s = 0; s < sampling.samples; ++s) {
    for (int i = 0; i < n; ++i) {
      const Joint& j = model.joints()[i];
      // Without a limit on one side: a range of 2π (or 2 m) from the other, or about 0.
      const double wide = j.type == JointType::Prismatic ? 1.0 : M_PI;
      double lo = j.lower, hi = j.upper;
      if (!std::isfinite(lo) && !std::isfinite(hi)) {
        lo = -wide;
        hi = wide;
      } else if (!std::isfinite(lo)) {
        lo = hi - 2 * wide;
      } else if (!std::isfinite(hi)) {
        hi = lo + 2 * wide;
      }
      q[i] = lo + (hi - lo) * unit();
    }
    checker.set_configuration(q);
    for (int k : sampled) {
      SelfCollisionPair& p = m.pairs[k];
      const double d = checker.body_distance(p.body1, p.body2);
      p.min_distance = std::min(p.min_distance, d);
      if (d <= 0.0) ++p.contacts;
    }
  }
  for (int k : sampled) {
    SelfCollisionPair& p = m.pairs[k];
    if (at_reference[k]) {
      p.verdict = SelfPairVerdict::Default;
    } else if (p.contacts >= sampling.always_fraction * sampling.samples) {
      p.verdict = SelfPairVerdict::Always;
    } else if (p.min_distance > sampling.never_margin) {
      p.verdict = SelfPairVerdict::Never;
    }
  }
  return m;
}

std::string srdf_disable_collisions(const SelfCollisionMatrix& matrix, const std::string& robot_name) {
  const auto reason = [](SelfPairVerdict v) {
    switch (v) {
      case SelfPairVerdict::Adjacent:
        return "Adjacent";
      case SelfPairVerdict::Default:
        return "Default";
      case SelfPairVerdict::Always:
        return "Always";
      default:
        return "Never";
    }
  };
  std::string out = "<?xml version=\"1.0\"?>\n";
  out += fmt::format(
      "<!-- Self-collision pairs left out, sampled by nullspace inspect --self-collisions: {} random "
      "configurations, seed {}; \"Always\": in contact in at least {:g} % of them; \"Never\": farther apart "
      "than {:g} mm "
      "in all of them (the closest approach is given beside each). -->\n",
      matrix.sampling.samples, matrix.sampling.seed, 100.0 * matrix.sampling.always_fraction,
      1e3 * matrix.sampling.never_margin);
  out += fmt::format("<robot name=\"{}\">\n", xml_escape(robot_name));
  for (const SelfCollisionPair& p : matrix.pairs) {
    if (p.verdict == SelfPairVerdict::Checked) continue;
    out += fmt::format("  <disable_collisions link1=\"{}\" link2=\"{}\" reason=\"{}\"/>", xml_escape(p.link1),
                       xml_escape(p.link2), reason(p.verdict));
    if (p.verdict == SelfPairVerdict::Never)
      out += fmt::format(" <!-- closest {:.1f} mm -->", 1e3 * p.min_distance);
    out += "\n";
  }
  out += "</robot>\n";
  return out;
}

}  // namespace nullspace
