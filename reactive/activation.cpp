#include "nullspace/reactive/activation.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace nullspace::reactive {

double activation(double d, const ActivationParams& p) {
  const double dm = p.unity_gain_distance;
  const double d_o = p.influence_distance;
  if (!(d > dm)) return 1.0;  // also for NaN: the safe side
  if (d >= d_o) return 0.0;
  return 0.5 * (1.0 - std::cos(std::numbers::pi * (d - d_o) / (dm - d_o)));
}

double avoidance_speed(double d, const ActivationParams& p) {
  const double dm = p.unity_gain_distance;
  if (!(d > 0.0)) return p.max_speed;
  if (d >= dm) return 0.0;
  const double r = dm / d;
  return std::min(p.max_speed, p.nominal_speed * (r * r - 1.0));
}

void set_obstacle_activation(std::vector<ActivationParams>& per_obstacle, int obstacle,
                             const ActivationParams& base, const ActivationParams& params) {
  if (obstacle < 0) return;
  const auto k = static_cast<std::size_t>(obstacle);
  if (per_obstacle.size() <= k) per_obstacle.resize(k + 1, base);
  per_obstacle[k] = params;
}

}  // namespace nullspace::reactive
