// Settings of a run: the optional `control:` scene section (docs/scenes.md) and the flags of
// `nullspace run`, which override it.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "nullspace/reactive/activation.hpp"
#include "nullspace/reactive/dynamic_controller.hpp"
#include "nullspace/reactive/kinematic_controller.hpp"
#include "nullspace/reactive/objective.hpp"
#include "nullspace/reactive/velocity_strategy.hpp"
#include "nullspace/world/scene.hpp"
#include "nullspace/world/sensing.hpp"

namespace nullspace::episode {

/// The dynamic-level controller's settings (`control.dynamic:`; reactive/dynamic_controller.hpp).
struct DynamicSettings {
  double kp_position = 100.0;     // K_p, 1/s²
  double kv_position = 20.0;      // K_v, 1/s
  double kp_orientation = 100.0;  // 1/s²
  double kv_orientation = 20.0;   // 1/s
  double ki_position = 0.0;       // K_i, 1/s³ (0: no integral action)
  double ki_orientation = 0.0;    // 1/s³
  // The velocity saturation of the task's correction (reactive/dynamic_controller.hpp): the
  // operational point returns to a reference it lags behind at no more than these, and the
  // reference waits for it by as much.
  double correction_speed = 0.5;          // m/s
  double correction_angular_speed = 1.2;  // rad/s
  double null_damping = 10.0;             // K_n, 1/s: damping of the self-motion
  double null_stiffness =
      25.0;  // K_s, 1/s²: holds the self-motion (local; 0 where the plan's posture guides it)
  double posture_stiffness = 25.0;     // global, hybrid: null-space pull toward the plan's joints, 1/s²
  double virtual_force = 30.0;         // f_nom: virtual force at the unity-gain distance, N
  double max_force = 300.0;            // f_max, N
  double impedance_stiffness = 400.0;  // K of the critical points' impedance, 1/s²
  double impedance_damping = 40.0;     // D, 1/s
  double impedance_max_acceleration = 60.0;  // m/s²
  double torque_scale = 1.0;                 // fraction of the URDF effort limits used (≤ 1)
  double brake_bandwidth = 20.0;             // ω of the protective stop's braking, rad/s
  double model_error = 1.0;                  // the controller's model: masses and inertias × this factor
  // ω_o of the disturbance observer (episode/episode.cpp, DynamicLoop), rad/s: the torque the
  // model misses, estimated from the applied torques and the measured accelerations through a
  // first-order filter of this bandwidth, is added to the model's bias; 0: off.
  double observer_bandwidth = 50.0;
};

struct RunSettings {
  std::string strategy = "hybrid";       // global | local | hybrid | replan
  std::string controller = "kinematic";  // kinematic | dynamic
  // exact | redefined | approximate (kinematic) | virtual-force | impedance (dynamic) | none;
  // empty: the controller's default (exact, virtual-force)
  std::string avoidance;
  std::string priority = "lower";  // avoidance priority: lower | higher | blended
  std::uint32_t seed = 1;
  double dt = 1e-3;                   // control and simulation period, s
  double time_limit = 0.0;            // s; 0: reference duration + settle_time_limit
  double settle_time_limit = 10.0;    // s after the reference ends
  double max_speed = 0.25;            // m/s, operational point (local reference)
  double max_angular_speed = 0.6;     // rad/s
  double kp_position = 5.0;           // 1/s
  double kp_orientation = 5.0;        // 1/s
  double kp_joint = 5.0;              // 1/s, joint-space tracking (global)
  double influence_distance = 0.15;   // m, d_o
  double unity_gain_distance = 0.07;  // m, d_m
  double safety_distance = 0.01;      // m
  // The kinematic level's yield before a protective stop (reactive/kinematic_controller.hpp):
  // avoidance above tracking, blended in as the look-ahead distance falls from
  // safety_distance + yield_margin to safety_distance; `control.yield: false` stops instead.
  bool yield = true;
  double yield_margin = 0.01;             // m
  double nominal_avoidance_speed = 0.15;  // m/s
  double max_deceleration = 15.0;         // rad/s², the controller's braking for a protective stop
  // a_max per joint, rad/s² (m/s² for a prismatic joint): every command keeps the joint
  // accelerations within it (kinematic: the change per tick; dynamic: the expected q̈), and a run
  // whose arm exceeds it does not succeed. `control.max_acceleration`: one number for every joint
  // or one per joint; default kDefaultMaxAcceleration for every joint.
  Eigen::VectorXd max_acceleration;
  double velocity_scale = 0.8;         // fraction of the URDF velocity limits the controller may use
  double manipulability_weight = 0.0;  // null-space objective weights (reactive/objective.hpp)
  double joint_limit_weight = 0.5;
  double condition_number_weight = 0.0;
  std::string condition_measure = "rho";  // rho = √(σmax/σmin) (the lecture's) | kappa = σmax/σmin
  double gravity_torque_weight = 0.0;
  // The local reference's path: a straight line (default) or, with `control.path.arc`, an arc
  // about an axis (episode/reference.hpp, ArcReference); `task_frame: path` takes the goal's axes in
  // the frame that travels with it (x radial, y tangent, z along the axis) instead of the world's.
  std::optional<Eigen::Vector3d> arc_center, arc_axis;
  std::string task_frame = "world";       // world | path
  double posture_gain = 10.0;             // hybrid: null-space pull toward the plan's joints, 1/s
  std::string plan_objective = "length";  // length | clearance (plan.objective)
  double plan_margin = 0.02;              // m beyond the safety distance that the plan keeps
  double plan_velocity_scale = 0.5;       // fraction of the URDF velocity limits the plan is timed with
  std::string planner = "rrtconnect";
  double plan_time = 2.0;  // s
  // replan (episode/replanner.hpp): each replan's latency, s (plan.replan_time: the simulated
  // time the arm holds while the planner runs, and the solve's wall-clock safety net ×20), its
  // solve budget in planner iterations (plan.replan_iterations: a count, so that a run repeats on
  // any machine), and how many replans a run may make (plan.replans).
  double replan_time = 0.05;
  long replan_iterations = 2000;
  int max_replans = 5;
  DynamicSettings dynamic;
  // Faults injected in the loop (`run --fault`, a study's `faults:`), as given:
  // `KIND[:KEY=VALUE,...]` (episode/faults.hpp, docs/faults.md). Empty: none.
  std::vector<std::string> faults;
};

/// The default joint acceleration limit, rad/s²: a generic bound of the order that 7-axis arms'
/// datasheets give (Franka Emika Panda: 7.5 to 20 rad/s² by joint, so a real Panda needs its own
/// values in `control.max_acceleration`). Below it the dynamic controllers' avoidance of the
/// shipped crossing scene fails (measured: 15 and 20 collide, 25 and 30 succeed).
inline constexpr double kDefaultMaxAcceleration = 25.0;

/// a_max per joint of the settings for a robot of `dof` joints (the default where none is set).
Eigen::VectorXd acceleration_limits(const RunSettings& settings, int dof);

/// The kinematic avoidance method of a `control.avoidance` name (None for another name).
reactive::AvoidanceMethod avoidance_method(const std::string& name);

/// The activation of the avoidance (d_o, d_m, the nominal speed) of the settings.
reactive::ActivationParams activation_params(const RunSettings& settings);

/// The null-space objective's weights of the settings (gain 1, cap 1 rad/s, no posture term).
reactive::NullSpaceObjective null_space_objective(const RunSettings& settings);

/// The strategies by name: global, local, hybrid, replan (hybrid with online replanning).
const std::vector<std::string>& strategy_names();
/// Hybrid and replan: a plan tracked in task space with online avoidance.
inline bool tracks_plan_with_avoidance(const std::string& strategy) {
  return strategy == "hybrid" || strategy == "replan";
}

/// The avoidance methods of a controller ("kinematic", "dynamic"), its default first, "none" last.
const std::vector<std::string>& avoidance_methods(const std::string& controller);

/// Reads `control:` from the scene (unknown keys are errors with file:line:col).
RunSettings settings_from_scene(const Scene& scene);

/// The scene's optional `plan:` section (docs/planning.md): the planner's settings for `plan`,
/// `run` and `compare`; unset keys stay empty. Validated like the core keys.
struct PlanSection {
  std::optional<std::string> planner;    // one of planner_names()
  std::optional<double> time;            // planning budget, s
  std::optional<double> margin;          // m beyond the safety distance (run)
  std::optional<double> velocity_scale;  // fraction of the URDF velocity limits the plan is timed with
  std::optional<std::string> objective;  // length | clearance (optimizing planners)
  std::optional<std::uint32_t> seed;
  std::optional<double> replan_time;      // replan: each replan's latency, s
  std::optional<long> replan_iterations;  // replan: each replan's solve budget, planner iterations
  std::optional<int> replans;             // replan: most replans a run makes
};
PlanSection plan_section_from_scene(const Scene& scene);

/// Every field of the settings by name (dynamic: under "dynamic"); with the sensing settings
/// below, what a run's settings_digest is taken over.
nlohmann::json to_json(const RunSettings& settings);
nlohmann::json to_json(const SensingSettings& sensing);

/// The JSON text of j, indented as nlohmann::json::dump(indent). A string that is not UTF-8 (a
/// file name as the file system gave it) is written with U+FFFD in place of its bad bytes, where
/// dump() would throw. Every JSON file and digest we write goes through it.
std::string json_text(const nlohmann::json& j, int indent = -1);

/// FNV-1a 64 of the JSON's compact text (keys sorted, numbers in shortest round-trip form), as
/// 16 lowercase hex digits: equal settings give equal digests on every platform.
std::string settings_digest(const nlohmann::json& settings);

/// The controllers' options from the settings and the scene (operational point, goal axes, gains,
/// avoidance, limits). Dynamic: `planned` when a plan's joints hold the self-motion (then the
/// controller's own null-space stiffness is 0). What depends on the plan's clearance (hybrid's
/// per-obstacle activation) and the posture task are the episode's to set.
reactive::DynamicControllerOptions dynamic_controller_options(const RunSettings& settings, const Scene& scene,
                                                              bool planned);
reactive::KinematicControllerOptions kinematic_controller_options(const RunSettings& settings,
                                                                  const Scene& scene);

}  // namespace nullspace::episode
