// Smooth activation of an obstacle task and its avoidance speed, as functions of the distance d
// between a robot point and an obstacle (Petrič, Gams, Likar & Žlajpah, "Obstacle Avoidance
// with Industrial Robots", in Motion and Operation Planning of Robotic Systems, Springer 2015;
// Petrič & Žlajpah, RAS 61(9), 2013):
//   λ(d) = 1                                        d ≤ d_m   (unity-gain distance)
//        = ½ (1 − cos(π (d − d_o)/(d_m − d_o)))     d_m < d < d_o
//        = 0                                        d ≥ d_o   (influence distance)
//   v(d) = v_nom ((d_m/d)² − 1) for 0 < d < d_m, else 0; capped at v_max (and v_max for d ≤ 0).
// λ is C¹: its derivative vanishes at d_m and d_o.
#pragma once

#include <vector>

namespace nullspace::reactive {

struct ActivationParams {
  double influence_distance = 0.15;   // d_o, m
  double unity_gain_distance = 0.08;  // d_m < d_o, m
  double nominal_speed = 0.1;         // v_nom, m/s
  double max_speed = 1.0;             // cap of v(d), m/s
};

/// λ(d) in [0, 1].
double activation(double d, const ActivationParams& p);
/// v(d) ≥ 0, m/s, away from the obstacle.
double avoidance_speed(double d, const ActivationParams& p);

/// Sets obstacle `obstacle`'s entry of a per-obstacle table (the controllers' obstacle_activation),
/// growing it with `base` (the default every other obstacle keeps). May allocate.
void set_obstacle_activation(std::vector<ActivationParams>& per_obstacle, int obstacle,
                             const ActivationParams& base, const ActivationParams& params);

}  // namespace nullspace::reactive
