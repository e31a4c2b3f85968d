#include "nullspace/episode/run_settings.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "nullspace/models/kinematics.hpp"
#include "nullspace/planning/planner.hpp"
#include "nullspace/reactive/dynamic_controller.hpp"
#include "nullspace/reactive/kinematic_controller.hpp"
#include "nullspace/world/yaml_reader.hpp"

namespace nullspace::episode {

const std::vector<std::string>& strategy_names() {
  static const std::vector<std::string> names = {"global", "local", "hybrid", "replan"};
  return names;
}

const std::vector<std::string>& avoidance_methods(const std::string& controller) {
  static const std::vector<std::string> kinematic = {"exact", "redefined", "approximate", "none"};
  static const std::vector<std::string> dynamic = {"virtual-force", "impedance", "none"};
  return controller == "dynamic" ? dynamic : kinematic;
}

namespace {

void read_dynamic(const YamlReader& r, const YAML::Node& c, const std::string& ctx, DynamicSettings& d) {
  r.expect_map(c, ctx, {"kp_position",       "kv_position",
                        "kp_orientation",    "kv_orientation",
                        "ki_position",       "ki_orientation",
                        "null_damping",      "null_stiffness",
                        "posture_stiffness", "virtual_force",
                        "max_force",         "impedance_stiffness",
                        "impedance_damping", "impedance_max_acceleration",
                        "torque_scale",      "brake_bandwidth",
                        "model_error",       "observer_bandwidth",
                        "correction_speed",  "correction_angular_speed"});
  auto positive = [&](const char* key, double& out) {
    if (const YAML::Node n = YamlReader::optional(c, key)) out = r.positive(n, ctx + "." + key);
  };
  auto non_negative = [&](const char* key, double& out) {
    if (const YAML::Node n = YamlReader::optional(c, key)) out = r.non_negative(n, ctx + "." + key);
  };
  positive("kp_position", d.kp_position);
  positive("kv_position", d.kv_position);
  positive("kp_orientation", d.kp_orientation);
  positive("kv_orientation", d.kv_orientation);
  non_negative("ki_position", d.ki_position);
  non_negative("ki_orientation", d.ki_orientation);
  positive("correction_speed", d.correction_speed);
  positive("correction_angular_speed", d.correction_angular_speed);
  non_negative("null_damping", d.null_damping);
  non_negative("null_stiffness", d.null_stiffness);
  non_negative("posture_stiffness", d.posture_stiffness);
  positive("virtual_force", d.virtual_force);
  positive("max_force", d.max_force);
  positive("impedance_stiffness", d.impedance_stiffness);
  non_negative("impedance_damping", d.impedance_damping);
  positive("impedance_max_acceleration", d.impedance_max_acceleration);
  positive("torque_scale", d.torque_scale);
  positive("brake_bandwidth", d.brake_bandwidth);
  positive("model_error", d.model_error);
  non_negative("observer_bandwidth", d.observer_bandwidth);
  if (d.torque_scale > 1.0) r.fail(c, ctx, "torque_scale must be at most 1");
  if (d.max_force < d.virtual_force) {
    r.fail(c, ctx,
           fmt::format("max_force {} must be at least virtual_force {}", d.max_force, d.virtual_force));
  }
}

}  // namespace

PlanSection plan_section_from_scene(const Scene& scene) {
  PlanSection p;
  const auto it = scene.sections.find("plan");
  if (it == scene.sections.end()) return p;
  const YamlReader r(scene.path);
  const YAML::Node& c = it->second;
  r.expect_map(c, "plan",
               {"planner", "time", "margin", "velocity_scale", "objective", "seed", "replan_time",
                "replan_iterations", "replans"});
  if (const YAML::Node n = YamlReader::optional(c, "planner")) {
    const std::string v = r.string(n, "plan.planner");
    const auto& names = planner_names();
    if (std::find(names.begin(), names.end(), v) == names.end()) {
      std::string list;
      for (const auto& a : names) list += (list.empty() ? "" : ", ") + a;
      r.fail(n, "plan.planner", fmt::format("unknown planner '{}' (expected one of: {})", v, list));
    }
    p.planner = v;
  }
  if (const YAML::Node n = YamlReader::optional(c, "time")) p.time = r.positive(n, "plan.time");
  if (const YAML::Node n = YamlReader::optional(c, "margin")) p.margin = r.non_negative(n, "plan.margin");
  if (const YAML::Node n = YamlReader::optional(c, "velocity_scale")) {
    p.velocity_scale = r.positive(n, "plan.velocity_scale");
    if (*p.velocity_scale > 1.0) r.fail(n, "plan.velocity_scale", "must be at most 1");
  }
  if (const YAML::Node n = YamlReader::optional(c, "objective")) {
    const std::string v = r.string(n, "plan.objective");
    if (v != "length" && v != "clearance")
      r.fail(n, "plan.objective", fmt::format("unknown value '{}' (expected one of: length, clearance)", v));
    p.objective = v;
  }
  if (const YAML::Node n = YamlReader::optional(c, "seed")) {
    const double v = r.non_negative(n, "plan.seed");
    if (v != std::floor(v) || v > 4294967295.0) r.fail(n, "plan.seed", "must be a whole number below 2^32");
    p.seed = static_cast<std::uint32_t>(v);
  }
  if (const YAML::Node n = YamlReader::optional(c, "replan_time"))
    p.replan_time = r.positive(n, "plan.replan_time");
  if (const YAML::Node n = YamlReader::optional(c, "replan_iterations")) {
    const double v = r.positive(n, "plan.replan_iterations");
    if (v != std::floor(v) || v > 1e9)
      r.fail(n, "plan.replan_iterations", "must be a whole number from 1 to 10^9");
    p.replan_iterations = static_cast<long>(v);
  }
  if (const YAML::Node n = YamlReader::optional(c, "replans")) {
    const double v = r.non_negative(n, "plan.replans");
    if (v != std::floor(v) || v > 100.0) r.fail(n, "plan.replans", "must be a whole number from 0 to 100");
    p.replans = static_cast<int>(v);
  }
  return p;
}

Eigen::VectorXd acceleration_limits(const RunSettings& settings, int dof) {
  if (settings.max_acceleration.size() == dof) return settings.max_acceleration;
  return Eigen::VectorXd::Constant(dof, kDefaultMaxAcceleration);
}

reactive::AvoidanceMethod avoidance_method(const std::string& name) {
  if (name == "exact") return reactive::AvoidanceMethod::Exact;
  if (name == "redefined") return reactive::AvoidanceMethod::Redefined;
  if (name == "approximate") return reactive::AvoidanceMethod::Approximate;
  return reactive::AvoidanceMethod::None;
}

reactive::ActivationParams activation_params(const RunSettings& settings) {
  reactive::ActivationParams a;
  a.influence_distance = settings.influence_distance;
  a.unity_gain_distance = settings.unity_gain_distance;
  a.nominal_speed = settings.nominal_avoidance_speed;
  return a;
}

reactive::NullSpaceObjective null_space_objective(const RunSettings& settings) {
  reactive::NullSpaceObjective o;
  o.manipulability = settings.manipulability_weight;
  o.joint_limits = settings.joint_limit_weight;
  o.condition_number = settings.condition_number_weight;
  o.condition_measure = settings.condition_measure == "kappa" ? reactive::ConditionMeasure::Kappa
                                                              : reactive::ConditionMeasure::Rho;
  o.gravity_torque = settings.gravity_torque_weight;
  return o;
}

RunSettings settings_from_scene(const Scene& scene) {
  RunSettings s;
  // The plan: section first; control.planner / plan_* say the same and may not contradict it.
  const PlanSection plan = plan_section_from_scene(scene);
  if (plan.planner) s.planner = *plan.planner;
  if (plan.time) s.plan_time = *plan.time;
  if (plan.margin) s.plan_margin = *plan.margin;
  if (plan.velocity_scale) s.plan_velocity_scale = *plan.velocity_scale;
  if (plan.seed) s.seed = *plan.seed;
  if (plan.objective) s.plan_objective = *plan.objective;
  if (plan.replan_time) s.replan_time = *plan.replan_time;
  if (plan.replans) s.max_replans = *plan.replans;
  if (plan.replan_iterations) s.replan_iterations = *plan.replan_iterations;
  const auto it = scene.sections.find("control");
  if (it == scene.sections.end()) return s;
  const YamlReader r(scene.path);
  const YAML::Node& c = it->second;
  const std::string ctx = "control";
  r.expect_map(c, ctx,
               {"strategy", "controller", "avoidance", "priority", "dt", "time_limit", "max_speed",
                "max_angular_speed", "kp_position", "kp_orientation", "kp_joint", "influence_distance",
                "unity_gain_distance", "safety_distance", "yield", "yield_margin", "avoidance_speed",
                "velocity_scale", "manipulability_weight", "joint_limit_weight", "condition_number_weight",
                "condition_measure", "gravity_torque_weight", "posture_gain", "planner", "plan_time",
                "plan_margin", "plan_velocity_scale", "max_deceleration", "max_acceleration", "dynamic",
                // read by multi_task_settings (extra_tasks.hpp)
                "tasks", "tracking_priority", "avoidance_priority", "scheme", "path", "task_frame"});
  auto choice = [&](const char* key, std::string& out, std::initializer_list<const char*> allowed) {
    const YAML::Node n = YamlReader::optional(c, key);
    if (!n) return;
    const std::string v = r.string(n, ctx + "." + key);
    std::string list;
    for (const char* a : allowed) {
      if (v == a) {
        out = v;
        return;
      }
      list += (list.empty() ? "" : ", ") + std::string(a);
    }
    r.fail(n, ctx + "." + key, fmt::format("unknown value '{}' (expected one of: {})", v, list));
  };
  auto positive = [&](const char* key, double& out) {
    if (const YAML::Node n = YamlReader::optional(c, key)) out = r.positive(n, ctx + "." + key);
  };
  auto non_negative = [&](const char* key, double& out) {
    if (const YAML::Node n = YamlReader::optional(c, key)) out = r.non_negative(n, ctx + "." + key);
  };
  choice("strategy", s.strategy, {"global", "local", "hybrid", "replan"});
  choice("controller", s.controller, {"kinematic", "dynamic"});
  choice("avoidance", s.avoidance,
         {"exact", "redefined", "approximate", "virtual-force", "impedance", "none"});
  choice("priority", s.priority, {"lower", "higher", "blended"});
  positive("dt", s.dt);
  non_negative("time_limit", s.time_limit);
  positive("max_speed", s.max_speed);
  positive("max_angular_speed", s.max_angular_speed);
  positive("kp_position", s.kp_position);
  positive("kp_orientation", s.kp_orientation);
  positive("kp_joint", s.kp_joint);
  positive("influence_distance", s.influence_distance);
  positive("unity_gain_distance", s.unity_gain_distance);
  non_negative("safety_distance", s.safety_distance);
  if (const YAML::Node n = YamlReader::optional(c, "yield")) s.yield = r.boolean(n, ctx + ".yield");
  non_negative("yield_margin", s.yield_margin);
  positive("avoidance_speed", s.nominal_avoidance_speed);
  positive("velocity_scale", s.velocity_scale);
  positive("max_deceleration", s.max_deceleration);
  if (const YAML::Node n = YamlReader::optional(c, "max_acceleration")) {
    const int dof = scene.model.dof();
    const std::string key = ctx + ".max_acceleration";
    if (n.IsSequence()) {
      s.max_acceleration = r.numbers(n, key, dof);
    } else {
      s.max_acceleration = Eigen::VectorXd::Constant(dof, r.positive(n, key));
    }
    if (!(s.max_acceleration.array() > 0.0).all())
      r.fail(n, key, "every acceleration limit must be positive (expected rad/s²)");
  }
  non_negative("manipulability_weight", s.manipulability_weight);
  non_negative("joint_limit_weight", s.joint_limit_weight);
  non_negative("condition_number_weight", s.condition_number_weight);
  choice("condition_measure", s.condition_measure, {"rho", "kappa"});
  non_negative("gravity_torque_weight", s.gravity_torque_weight);
  non_negative("posture_gain", s.posture_gain);
  for (const char* key : {"planner", "plan_time", "plan_margin", "plan_velocity_scale"}) {
    const bool in_plan = (std::string(key) == "planner" && plan.planner) ||
                         (std::string(key) == "plan_time" && plan.time) ||
                         (std::string(key) == "plan_margin" && plan.margin) ||
                         (std::string(key) == "plan_velocity_scale" && plan.velocity_scale);
    if (const YAML::Node n = YamlReader::optional(c, key); n && in_plan)
      r.fail(n, ctx + "." + key, "given in the plan: section too (expected it in one place)");
  }
  if (const YAML::Node n = YamlReader::optional(c, "planner")) s.planner = r.string(n, ctx + ".planner");
  positive("plan_time", s.plan_time);
  non_negative("plan_margin", s.plan_margin);
  positive("plan_velocity_scale", s.plan_velocity_scale);
  if (const YAML::Node path = YamlReader::optional(c, "path")) {
    r.expect_map(path, ctx + ".path", {"arc"});
    const YAML::Node arc = r.required(path, "arc", ctx + ".path");
    r.expect_map(arc, ctx + ".path.arc", {"center", "axis"});
    s.arc_center = r.vector3(r.required(arc, "center", ctx + ".path.arc"), ctx + ".path.arc.center");
    const YAML::Node axis = r.required(arc, "axis", ctx + ".path.arc");
    s.arc_axis = r.vector3(axis, ctx + ".path.arc.axis");
    if (!(s.arc_axis->norm() > 1e-9)) r.fail(axis, ctx + ".path.arc.axis", "is zero (expected a direction)");
    RobotData data(scene.model);
    forward_kinematics(scene.model, data, scene.robot.start);
    const Eigen::Vector3d a = s.arc_axis->normalized(), r0 = scene.operational_point(data).p - *s.arc_center;
    if (!((r0 - a * a.dot(r0)).norm() > 1e-6))
      r.fail(arc, ctx + ".path.arc",
             "the start's operational point lies on the axis (expected it off the axis)");
    if (s.strategy != "local")
      r.fail(path, ctx + ".path",
             fmt::format("is the local reference's (the strategy here is '{}')", s.strategy));
  }
  choice("task_frame", s.task_frame, {"world", "path"});
  if (s.task_frame == "path" && !s.arc_center)
    r.fail(YamlReader::optional(c, "task_frame"), ctx + ".task_frame", "'path' needs control.path.arc");
  if (const YAML::Node n = YamlReader::optional(c, "dynamic"))
    read_dynamic(r, n, ctx + ".dynamic", s.dynamic);
  if (s.unity_gain_distance >= s.influence_distance) {
    r.fail(c, ctx,
           fmt::format("unity_gain_distance {} must be below influence_distance {}", s.unity_gain_distance,
                       s.influence_distance));
  }
  if (s.velocity_scale > 1.0) r.fail(c, ctx, "velocity_scale must be at most 1");
  if (s.plan_velocity_scale > 1.0) r.fail(c, ctx, "plan_velocity_scale must be at most 1");
  return s;
}

namespace {

// Every field but the replan strategy's (to_json adds those for it).
nlohmann::json settings_json(const RunSettings& s) {
  const DynamicSettings& d = s.dynamic;
  return {
      {"strategy", s.strategy},
      {"controller", s.controller},
      {"avoidance", s.avoidance},
      {"priority", s.priority},
      {"seed", s.seed},
      {"dt", s.dt},
      {"time_limit", s.time_limit},
      {"settle_time_limit", s.settle_time_limit},
      {"max_speed", s.max_speed},
      {"max_angular_speed", s.max_angular_speed},
      {"kp_position", s.kp_position},
      {"kp_orientation", s.kp_orientation},
      {"kp_joint", s.kp_joint},
      {"influence_distance", s.influence_distance},
      {"unity_gain_distance", s.unity_gain_distance},
      {"safety_distance", s.safety_distance},
      {"yield", s.yield},
      {"yield_margin", s.yield_margin},
      {"nominal_avoidance_speed", s.nominal_avoidance_speed},
      {"max_deceleration", s.max_deceleration},
      {"max_acceleration", s.max_acceleration.size()
                               ? std::vector<double>(s.max_acceleration.data(),
                                                     s.max_acceleration.data() + s.max_acceleration.size())
                               : std::vector<double>{}},
      {"velocity_scale", s.velocity_scale},
      {"manipulability_weight", s.manipulability_weight},
      {"joint_limit_weight", s.joint_limit_weight},
      {"condition_number_weight", s.condition_number_weight},
      {"condition_measure", s.condition_measure},
      {"gravity_torque_weight", s.gravity_torque_weight},
      {"task_frame", s.task_frame},
      {"path", s.arc_center
                   ? nlohmann::json{{"arc",
                                     {{"center", {s.arc_center->x(), s.arc_center->y(), s.arc_center->z()}},
                                      {"axis", {s.arc_axis->x(), s.arc_axis->y(), s.arc_axis->z()}}}}}
                   : nlohmann::json("line")},
      {"posture_gain", s.posture_gain},
      {"plan_objective", s.plan_objective},
      {"plan_margin", s.plan_margin},
      {"plan_velocity_scale", s.plan_velocity_scale},
      {"planner", s.planner},
      {"plan_time", s.plan_time},
      {"dynamic",
       {{"kp_position", d.kp_position},
        {"kv_position", d.kv_position},
        {"kp_orientation", d.kp_orientation},
        {"kv_orientation", d.kv_orientation},
        {"ki_position", d.ki_position},
        {"ki_orientation", d.ki_orientation},
        {"null_damping", d.null_damping},
        {"null_stiffness", d.null_stiffness},
        {"posture_stiffness", d.posture_stiffness},
        {"virtual_force", d.virtual_force},
        {"max_force", d.max_force},
        {"impedance_stiffness", d.impedance_stiffness},
        {"impedance_damping", d.impedance_damping},
        {"impedance_max_acceleration", d.impedance_max_acceleration},
        {"torque_scale", d.torque_scale},
        {"brake_bandwidth", d.brake_bandwidth},
        {"model_error", d.model_error}}}};
}

}  // namespace

nlohmann::json to_json(const RunSettings& s) {
  nlohmann::json j = settings_json(s);
  if (s.strategy == "replan") {  // only there, so that the other strategies' digests stay as they were
    j["replan_time"] = s.replan_time;
    j["replan_iterations"] = s.replan_iterations;
    j["max_replans"] = s.max_replans;
  }
  if (!s.faults.empty()) j["faults"] = s.faults;  // likewise: a run without faults keeps its digest
  if (s.controller == "dynamic" && s.dynamic.observer_bandwidth > 0.0)  // a kinematic run keeps its digest
    j["dynamic"]["observer_bandwidth"] = s.dynamic.observer_bandwidth;
  if (s.controller == "dynamic") {
    j["dynamic"]["correction_speed"] = s.dynamic.correction_speed;
    j["dynamic"]["correction_angular_speed"] = s.dynamic.correction_angular_speed;
  }
  return j;
}

nlohmann::json to_json(const SensingSettings& s) {
  const Eigen::Matrix3d& R = s.X_WS.R;
  return {
      {"mode", std::string(to_string(s.mode))},
      {"sensor_xyz", {s.X_WS.p.x(), s.X_WS.p.y(), s.X_WS.p.z()}},
      {"sensor_rotation", {R(0, 0), R(0, 1), R(0, 2), R(1, 0), R(1, 1), R(1, 2), R(2, 0), R(2, 1), R(2, 2)}},
      {"fov_deg", {s.fov_h_deg, s.fov_v_deg}},
      {"resolution_px", {s.width_px, s.height_px}},
      {"range_m", s.range},
      {"rate_hz", s.rate_hz},
      {"voxel_m", s.voxel},
      {"bounds_min", {s.bounds_min.x(), s.bounds_min.y(), s.bounds_min.z()}},
      {"bounds_max", {s.bounds_max.x(), s.bounds_max.y(), s.bounds_max.z()}}};
}

std::string json_text(const nlohmann::json& j, int indent) {
  return j.dump(indent, ' ', false, nlohmann::json::error_handler_t::replace);
}

std::string settings_digest(const nlohmann::json& settings) {
  std::uint64_t h = 0xcbf29ce484222325ull;  // FNV-1a 64: offset basis and prime
  for (const unsigned char c : json_text(settings)) {
    h ^= c;
    h *= 0x100000001b3ull;
  }
  return fmt::format("{:016x}", h);
}

namespace {

reactive::AxesMask goal_axes(const Scene& scene) {
  reactive::AxesMask axes;
  axes.fill(false);
  for (int a : scene.goal.axes) axes[a] = true;
  return axes;
}

reactive::DynamicAvoidance dynamic_avoidance(const std::string& name) {
  if (name == "virtual-force") return reactive::DynamicAvoidance::VirtualForce;
  if (name == "impedance") return reactive::DynamicAvoidance::Impedance;
  return reactive::DynamicAvoidance::None;
}

reactive::AvoidancePriority avoidance_priority(const std::string& name) {
  if (name == "higher") return reactive::AvoidancePriority::Higher;
  if (name == "blended") return reactive::AvoidancePriority::Blended;
  return reactive::AvoidancePriority::Lower;
}

// What both controllers take alike: the operational point and goal axes, the period, the safety
// distance and the yield, and the joint limits they keep.
template <typename Options>
void set_common_options(Options& o, const RunSettings& s, const Scene& scene) {
  o.pose.frame = scene.robot.tip_frame;
  o.pose.p_F = scene.robot.X_TO.p;
  o.pose.axes = goal_axes(scene);
  o.dt = s.dt;
  o.safety_distance = s.safety_distance;
  o.yield = s.yield;
  o.yield_margin = s.yield_margin;
  o.velocity_scale = s.velocity_scale;
  o.max_deceleration = s.max_deceleration;
  o.max_acceleration = acceleration_limits(s, scene.model.dof());
}

}  // namespace

reactive::DynamicControllerOptions dynamic_controller_options(const RunSettings& s, const Scene& scene,
                                                              bool planned) {
  reactive::DynamicControllerOptions o;
  set_common_options(o, s, scene);
  const DynamicSettings& d = s.dynamic;
  o.kp_position = d.kp_position;
  o.kv_position = d.kv_position;
  o.kp_orientation = d.kp_orientation;
  o.kv_orientation = d.kv_orientation;
  o.ki_position = d.ki_position;
  o.ki_orientation = d.ki_orientation;
  o.max_correction_speed = d.correction_speed;
  o.max_correction_angular_speed = d.correction_angular_speed;
  static_cast<reactive::NullSpaceObjective&>(o.null_space) = null_space_objective(s);
  o.null_space.damping = d.null_damping;
  o.null_space.stiffness = planned ? 0.0 : d.null_stiffness;
  o.avoidance = dynamic_avoidance(s.avoidance);
  o.activation = activation_params(s);
  o.virtual_force.nominal_force = d.virtual_force;
  o.virtual_force.max_force = d.max_force;
  o.impedance.stiffness = d.impedance_stiffness;
  o.impedance.damping = d.impedance_damping;
  o.impedance.max_acceleration = d.impedance_max_acceleration;
  o.torque_scale = d.torque_scale;
  o.brake_bandwidth = d.brake_bandwidth;
  return o;
}

reactive::KinematicControllerOptions kinematic_controller_options(const RunSettings& s, const Scene& scene) {
  reactive::KinematicControllerOptions ko;
  set_common_options(ko, s, scene);
  ko.pose.kp_position = s.kp_position;
  ko.pose.kp_orientation = s.kp_orientation;
  ko.avoidance.method = avoidance_method(s.avoidance);
  ko.avoidance.priority = avoidance_priority(s.priority);
  ko.avoidance.activation = activation_params(s);
  ko.objective = null_space_objective(s);
  return ko;
}

}  // namespace nullspace::episode
