#include "nullspace/episode/extra_tasks.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>

#include "nullspace/models/error.hpp"
#include "nullspace/models/kinematics.hpp"
#include "nullspace/reactive/measures.hpp"
#include "nullspace/reactive/objective.hpp"
#include "nullspace/reactive/velocity_strategy.hpp"
#include "nullspace/world/yaml_reader.hpp"

namespace nullspace::episode {
namespace {

struct SchemeName {
  const char* name;
  reactive::Scheme scheme;
};
constexpr SchemeName kSchemes[] = {{"augmented", reactive::Scheme::Augmented},
                                   {"successive", reactive::Scheme::Successive},
                                   {"extended", reactive::Scheme::Extended},
                                   {"dls-extended", reactive::Scheme::DlsExtended},
                                   {"extended-priority-dls", reactive::Scheme::ExtendedPriorityDls}};

int priority_value(const YamlReader& r, const YAML::Node& n, const std::string& ctx) {
  const double v = r.number(n, ctx);
  if (v < 0.0 || v != std::floor(v) || v > 100.0)
    r.fail(n, ctx, "expected an integer from 0 (highest) to 100");
  return static_cast<int>(v);
}

// Axes as row indices [x, y, z, rx, ry, rz]; `linear_only` allows x, y, z only.
std::vector<int> read_axes(const YamlReader& r, const YAML::Node& n, const std::string& ctx,
                           bool linear_only) {
  static const char* names[] = {"x", "y", "z", "rx", "ry", "rz"};
  const int count = linear_only ? 3 : 6;
  const std::string expected = linear_only ? "x, y, z" : "x, y, z, rx, ry, rz";
  if (!n.IsSequence() || n.size() == 0) r.fail(n, ctx, "expected a non-empty sequence of " + expected);
  std::vector<int> rows;
  for (std::size_t i = 0; i < n.size(); ++i) {
    const std::string c = fmt::format("{}[{}]", ctx, i);
    const std::string a = r.string(n[i], c);
    int row = -1;
    for (int k = 0; k < count; ++k) {
      if (a == names[k]) row = k;
    }
    if (row < 0) r.fail(n[i], c, fmt::format("unknown axis '{}' (expected one of: {})", a, expected));
    if (std::find(rows.begin(), rows.end(), row) != rows.end())
      r.fail(n[i], c, fmt::format("axis '{}' given twice", a));
    rows.push_back(row);
  }
  std::sort(rows.begin(), rows.end());
  return rows;
}

reactive::AxesMask mask_of(const std::vector<int>& axes) {
  reactive::AxesMask m;
  m.fill(false);
  for (int a : axes) m[a] = true;
  return m;
}

ExtraTaskSpec read_task(const YamlReader& r, const YAML::Node& t, const std::string& ctx,
                        const Scene& scene) {
  ExtraTaskSpec spec;
  if (!t.IsMap()) r.fail(t, ctx, "expected a map with a kind (com, pose or posture)");
  const YAML::Node kind = YamlReader::optional(t, "kind");
  if (!kind) r.fail(t, ctx, "missing key 'kind' (expected com, pose or posture)");
  const std::string k = r.string(kind, ctx + ".kind");
  const RobotModel& model = scene.model;
  if (k == "com") {
    spec.kind = ExtraTaskKind::Com;
    r.expect_map(t, ctx, {"kind", "axes", "target", "priority", "gain", "tolerance"});
    if (const YAML::Node n = YamlReader::optional(t, "axes")) {
      spec.com_axes = {false, false, false};
      for (int a : read_axes(r, n, ctx + ".axes", true)) spec.com_axes[a] = true;
    }
    if (const YAML::Node n = YamlReader::optional(t, "target")) {
      spec.com_target = r.vector3(n, ctx + ".target");
      spec.has_target = true;
    }
    if (const YAML::Node n = YamlReader::optional(t, "tolerance"))
      spec.tolerance = r.positive(n, ctx + ".tolerance");
  } else if (k == "pose") {
    spec.kind = ExtraTaskKind::Pose;
    r.expect_map(t, ctx, {"kind", "tip", "tool", "pose", "axes", "priority", "gain", "tolerance"});
    const YAML::Node tip = r.required(t, "tip", ctx);
    spec.tip = r.string(tip, ctx + ".tip");
    spec.frame = model.frame_index(spec.tip);
    if (spec.frame < 0)
      r.fail(tip, ctx + ".tip", fmt::format("unknown link '{}' of robot '{}'", spec.tip, model.name()));
    if (spec.frame == scene.robot.tip_frame) {
      r.fail(tip, ctx + ".tip", fmt::format("'{}' is the goal's own tip (expected another link)", spec.tip));
    }
    if (const YAML::Node n = YamlReader::optional(t, "tool")) spec.X_TO = r.pose(n, ctx + ".tool");
    spec.X_WG = r.pose(r.required(t, "pose", ctx), ctx + ".pose");
    if (const YAML::Node n = YamlReader::optional(t, "axes"))
      spec.axes = read_axes(r, n, ctx + ".axes", false);
    if (const YAML::Node n = YamlReader::optional(t, "tolerance")) {
      r.expect_map(n, ctx + ".tolerance", {"position", "orientation"});
      if (const YAML::Node p = YamlReader::optional(n, "position"))
        spec.tolerance = r.positive(p, ctx + ".tolerance.position");
      if (const YAML::Node o = YamlReader::optional(n, "orientation")) {
        spec.orientation_tolerance = r.positive(o, ctx + ".tolerance.orientation");
      }
    }
  } else if (k == "posture") {
    spec.kind = ExtraTaskKind::Posture;
    r.expect_map(t, ctx, {"kind", "target", "priority", "gain"});
    spec.q_target = scene.robot.start;
    if (const YAML::Node n = YamlReader::optional(t, "target")) {
      spec.q_target = r.numbers(n, ctx + ".target", model.dof());
      for (int i = 0; i < model.dof(); ++i) {
        if (spec.q_target[i] < model.lower_limits()[i] || spec.q_target[i] > model.upper_limits()[i]) {
          r.fail(n[i], "",
                 fmt::format("{}.target[{}] (joint '{}') = {} is outside the limits [{}, {}]", ctx, i,
                             model.joints()[i].name, spec.q_target[i], model.lower_limits()[i],
                             model.upper_limits()[i]));
        }
      }
    }
  } else {
    r.fail(kind, ctx + ".kind",
           fmt::format("unknown task kind '{}' (expected one of: com, pose, posture)", k));
  }
  if (const YAML::Node n = YamlReader::optional(t, "priority"))
    spec.priority = priority_value(r, n, ctx + ".priority");
  if (const YAML::Node n = YamlReader::optional(t, "gain")) spec.gain = r.positive(n, ctx + ".gain");
  return spec;
}

}  // namespace

MultiTaskSettings multi_task_settings(const Scene& scene, const RunSettings& settings) {
  MultiTaskSettings m;
  const auto it = scene.sections.find("control");
  if (it == scene.sections.end()) return m;
  const YamlReader r(scene.path);
  const YAML::Node& c = it->second;
  const YAML::Node tasks = YamlReader::optional(c, "tasks");
  const YAML::Node tp = YamlReader::optional(c, "tracking_priority");
  const YAML::Node scheme = YamlReader::optional(c, "scheme");
  const YAML::Node ap = YamlReader::optional(c, "avoidance_priority");
  if (tasks) {
    if (!tasks.IsSequence() || tasks.size() == 0) {
      r.fail(tasks, "control.tasks",
             "expected a non-empty sequence of tasks ({kind: com | pose | posture, ...})");
    }
    for (std::size_t i = 0; i < tasks.size(); ++i) {
      m.tasks.push_back(read_task(r, tasks[i], fmt::format("control.tasks[{}]", i), scene));
    }
  }
  if (tp) {
    if (!tasks) r.fail(tp, "control.tracking_priority", "only used with control.tasks");
    m.tracking_priority = priority_value(r, tp, "control.tracking_priority");
  }
  if (ap) {
    if (!tasks) r.fail(ap, "control.avoidance_priority", "only used with control.tasks");
    m.avoidance_priority = priority_value(r, ap, "control.avoidance_priority");
  }
  if (scheme) {
    if (!tasks) r.fail(scheme, "control.scheme", "only used with control.tasks");
    const std::string v = r.string(scheme, "control.scheme");
    bool found = false;
    std::string list;
    for (const SchemeName& s : kSchemes) {
      if (v == s.name) m.scheme = s.scheme, found = true;
      list += (list.empty() ? "" : ", ") + std::string(s.name);
    }
    if (!found)
      r.fail(scheme, "control.scheme", fmt::format("unknown scheme '{}' (expected one of: {})", v, list));
  }
  if (!m.active()) return m;
  if (settings.controller != "kinematic") {
    r.fail(tasks, "control.tasks",
           fmt::format("extra tasks need the kinematic controller (this run uses the {} controller)",
                       settings.controller));
  }
  if (settings.strategy == "global") {
    r.fail(tasks, "control.tasks",
           "extra tasks need the local or hybrid strategy (global tracks the plan's joints only)");
  }
  if (settings.priority == "blended") {
    r.fail(tasks, "control.tasks",
           "with extra tasks the avoidance priority is lower or higher (not blended)");
  }
  return m;
}

// ---------------------------------------------------------------------------------------------

reactive::MultiTaskControllerOptions multi_task_controller_options(const RunSettings& s, const Scene& scene,
                                                                   const MultiTaskSettings& multi,
                                                                   int max_pairs) {
  reactive::MultiTaskControllerOptions o;
  static_cast<reactive::KinematicControllerOptions&>(o) = kinematic_controller_options(s, scene);
  o.max_pairs = max_pairs;
  o.scheme = multi.scheme;
  o.tracking_priority = multi.tracking_priority;
  o.avoidance_priority = multi.avoidance_priority;
  RobotData data(scene.model);
  forward_kinematics(scene.model, data, scene.robot.start);
  const Eigen::Vector3d c_start = center_of_mass(scene.model, data);
  for (const ExtraTaskSpec& spec : multi.tasks) {
    reactive::TaskSpec t;
    t.priority = spec.priority;
    t.gain = spec.gain;
    switch (spec.kind) {
      case ExtraTaskKind::Com:
        t.kind = reactive::TaskSpec::Kind::Com;
        t.com_axes = spec.com_axes;
        t.com_target = spec.has_target ? spec.com_target : c_start;
        break;
      case ExtraTaskKind::Pose:
        t.kind = reactive::TaskSpec::Kind::Pose;
        t.frame = spec.frame;
        t.p_F = spec.X_TO.p;
        t.axes = mask_of(spec.axes);
        break;
      case ExtraTaskKind::Posture:
        t.kind = reactive::TaskSpec::Kind::Posture;
        t.q_target = spec.q_target;
        break;
    }
    o.tasks.push_back(std::move(t));
  }
  return o;
}

struct MultiTaskRun::Entry {
  const ExtraTaskSpec* spec = nullptr;
  std::unique_ptr<LineReference> line;  // pose
  reactive::PoseReference reference;    // pose: this tick's
  double max_error = 0.0;               // against the reference, over the run (m; posture: rad)
  double max_orientation_error = 0.0;   // pose, rad
};

MultiTaskRun::MultiTaskRun(const Scene& scene, const RunSettings& s, const MultiTaskSettings& multi,
                           const reactive::MultiTaskControllerOptions& options)
    : model_(scene.model), data_(scene.model), controller_(scene.model, options) {
  forward_kinematics(model_, data_, scene.robot.start);
  entries_.resize(multi.tasks.size());
  for (std::size_t i = 0; i < multi.tasks.size(); ++i) {
    const ExtraTaskSpec& spec = multi.tasks[i];
    Entry& e = entries_[i];
    e.spec = &spec;
    if (spec.kind == ExtraTaskKind::Pose) {
      const Transform X0 = frame_pose(model_, data_, spec.frame) * spec.X_TO;
      e.line = std::make_unique<LineReference>(X0, spec.X_WG, s.max_speed, s.max_angular_speed);
    }
  }
}

MultiTaskRun::~MultiTaskRun() = default;

const reactive::ControlOutput& MultiTaskRun::update(const RobotState& state,
                                                    const reactive::PoseReference& tracking, Clock clock,
                                                    std::span<const ProximityPair> pairs,
                                                    const Eigen::VectorXd* q_ref) {
  for (std::size_t i = 0; i < entries_.size(); ++i) {
    Entry& e = entries_[i];
    if (!e.line) continue;
    Transform X;
    Vector6d V;
    e.line->at(clock.t, X, V);
    e.reference.X_WD = Transform(X.R * e.spec->X_TO.R.transpose(), X.p);
    e.reference.V_WD = clock.rate * V;
    controller_.set_pose_reference(static_cast<int>(i), e.reference);
  }
  if (q_ref) controller_.set_posture_reference(*q_ref);
  // The tasks are evaluated unless the input is refused or the stop was latched before.
  const bool latched = controller_.protective_stop_latched();
  const reactive::ControlOutput& out = controller_.update(state, tracking, pairs);
  if (latched || out.status == reactive::ControlStatus::InvalidInput) return out;
  for (std::size_t i = 0; i < entries_.size(); ++i) {
    Entry& e = entries_[i];
    const int k = static_cast<int>(i);
    if (const reactive::PoseTask* pose = controller_.extra_pose_task(k)) {
      double ep = 0.0, eo = 0.0;
      pose_errors(e.reference.X_WD, pose->pose(), e.spec->axes, ep, eo);
      e.max_error = std::max(e.max_error, ep);
      e.max_orientation_error = std::max(e.max_orientation_error, eo);
    } else if (const reactive::ComTask* com = controller_.extra_com_task(k)) {
      const Eigen::Vector3d& c_target = controller_.com_target(k);
      double e2 = 0.0;
      for (int a = 0; a < 3; ++a) {
        if (e.spec->com_axes[a]) e2 += std::pow(c_target[a] - com->com()[a], 2);
      }
      e.max_error = std::max(e.max_error, std::sqrt(e2));
    } else {
      e.max_error = std::max(e.max_error, (e.spec->q_target - state.q).norm());
    }
  }
  return out;
}

nlohmann::json MultiTaskRun::task_metrics(const Eigen::VectorXd& q) {
  forward_kinematics(model_, data_, q);
  const Eigen::Vector3d c = center_of_mass(model_, data_);
  nlohmann::json all = nlohmann::json::array();
  for (std::size_t i = 0; i < entries_.size(); ++i) {
    const Entry& e = entries_[i];
    const ExtraTaskSpec& spec = *e.spec;
    nlohmann::json j;
    j["priority"] = spec.priority;
    if (spec.kind == ExtraTaskKind::Pose) {
      j["kind"] = "pose";
      j["tip"] = spec.tip;
      double ep = 0.0, eo = 0.0;
      const Transform X = frame_pose(model_, data_, spec.frame) * spec.X_TO;
      pose_errors(spec.X_WG, X, spec.axes, ep, eo);
      j["final_position_error_m"] = ep;
      j["final_orientation_error_rad"] = eo;
      j["max_tracking_error_m"] = e.max_error;
      j["reached"] = ep <= spec.tolerance && eo <= spec.orientation_tolerance;
      j["final_position_m"] = {X.p.x(), X.p.y(), X.p.z()};
    } else if (spec.kind == ExtraTaskKind::Com) {
      j["kind"] = "com";
      const Eigen::Vector3d& c_target = controller_.com_target(static_cast<int>(i));
      double e2 = 0.0;
      for (int a = 0; a < 3; ++a) {
        if (spec.com_axes[a]) e2 += std::pow(c_target[a] - c[a], 2);
      }
      j["target_m"] = {c_target.x(), c_target.y(), c_target.z()};
      j["final_error_m"] = std::sqrt(e2);
      j["max_error_m"] = e.max_error;
      j["reached"] = std::sqrt(e2) <= spec.tolerance;
    } else {
      j["kind"] = "posture";
      j["final_error_rad"] = (spec.q_target - q).norm();
      j["max_error_rad"] = e.max_error;
    }
    all.push_back(j);
  }
  return all;
}

namespace {

std::string scheme_name(reactive::Scheme scheme) {
  for (const SchemeName& s : kSchemes) {
    if (s.scheme == scheme) return s.name;
  }
  return reactive::to_string(scheme);
}

const char* kind_name(ExtraTaskKind kind) {
  return kind == ExtraTaskKind::Com ? "com" : kind == ExtraTaskKind::Pose ? "pose" : "posture";
}

nlohmann::json vector_json(const Eigen::VectorXd& v) {
  return std::vector<double>(v.data(), v.data() + v.size());
}
nlohmann::json rotation_json(const Eigen::Matrix3d& R) {
  return {R(0, 0), R(0, 1), R(0, 2), R(1, 0), R(1, 1), R(1, 2), R(2, 0), R(2, 1), R(2, 2)};
}

}  // namespace

nlohmann::json to_json(const MultiTaskSettings& multi) {
  nlohmann::json tasks = nlohmann::json::array();
  for (const ExtraTaskSpec& t : multi.tasks) {
    tasks.push_back({{"kind", kind_name(t.kind)},
                     {"priority", t.priority},
                     {"gain", t.gain},
                     {"com_axes", t.com_axes},
                     {"has_target", t.has_target},
                     {"com_target", vector_json(t.com_target)},
                     {"tip", t.tip},
                     {"tool_xyz", vector_json(t.X_TO.p)},
                     {"tool_rotation", rotation_json(t.X_TO.R)},
                     {"goal_xyz", vector_json(t.X_WG.p)},
                     {"goal_rotation", rotation_json(t.X_WG.R)},
                     {"axes", t.axes},
                     {"q_target", vector_json(t.q_target)},
                     {"tolerance", t.tolerance},
                     {"orientation_tolerance", t.orientation_tolerance}});
  }
  return {{"tasks", tasks},
          {"tracking_priority", multi.tracking_priority},
          {"avoidance_priority",
           multi.avoidance_priority ? nlohmann::json(*multi.avoidance_priority) : nlohmann::json(nullptr)},
          {"scheme", scheme_name(multi.scheme)}};
}

nlohmann::json priority_json(const RunSettings& s, const MultiTaskSettings& multi) {
  nlohmann::json p = {
      {"avoidance", nullptr}, {"scheme", nullptr}, {"tracking", nullptr}, {"tasks", nlohmann::json::array()}};
  const bool avoids = s.strategy != "global" && s.avoidance != "none";
  if (s.controller == "dynamic") {
    // Fixed by the method: virtual forces act in the task's null space, the impedance on the whole arm.
    if (avoids) p["avoidance"] = s.avoidance == "virtual-force" ? "null space" : "unprojected";
    p["scheme"] = "dynamically consistent";
    return p;
  }
  if (s.strategy == "global") return p;  // joint tracking alone
  if (avoids) p["avoidance"] = s.priority;
  if (avoids && multi.avoidance_priority) p["avoidance"] = *multi.avoidance_priority;
  if (multi.active()) {
    p["scheme"] = scheme_name(multi.scheme);
    p["tracking"] = multi.tracking_priority;
    for (const ExtraTaskSpec& t : multi.tasks) p["tasks"].push_back(t.priority);
  } else {
    const reactive::AvoidancePriority priority = s.priority == "higher" ? reactive::AvoidancePriority::Higher
                                                 : s.priority == "blended"
                                                     ? reactive::AvoidancePriority::Blended
                                                     : reactive::AvoidancePriority::Lower;
    p["scheme"] = scheme_name(reactive::default_scheme(avoidance_method(s.avoidance), priority));
  }
  return p;
}

void add_extra_metrics(nlohmann::json& metrics, const Scene& scene, const Eigen::VectorXd& q_final,
                       const Eigen::Matrix3d& R_WT, MultiTaskRun* multi) {
  const RobotModel& model = scene.model;
  RobotData data(model);
  // Manipulability √det(J Jᵀ) over the goal's axes at the operational point, start and end.
  Eigen::MatrixXd T = Eigen::MatrixXd::Zero(static_cast<int>(scene.goal.axes.size()), 6);
  for (std::size_t i = 0; i < scene.goal.axes.size(); ++i) {  // S R̃ᵀ, as reactive::PoseTask builds it
    const int a = scene.goal.axes[i];
    T.row(static_cast<int>(i)).segment<3>(a < 3 ? 0 : 3) = R_WT.col(a % 3).transpose();
  }
  reactive::Measures measures(model, 6);
  Matrix6Xd J = Matrix6Xd::Zero(6, model.dof());
  Eigen::VectorXd grad = Eigen::VectorXd::Zero(model.dof());
  auto at = [&](const Eigen::VectorXd& q, Transform& X, Eigen::Vector3d& c) {
    forward_kinematics(model, data, q);
    X = scene.operational_point(data);
    c = center_of_mass(model, data);
    frame_jacobian(model, data, scene.robot.tip_frame, J, scene.robot.X_TO.p);
    return measures.manipulability(J, T, grad);
  };
  Transform X0, X1;
  Eigen::Vector3d c0, c1;
  metrics["start_manipulability"] = at(scene.robot.start, X0, c0);
  metrics["final_manipulability"] = at(q_final, X1, c1);
  // The other two measures of the null-space objective (reactive/objective.hpp): κ = σmax/σmin
  // over the same rows (null when singular), and gᵀWg with W = diag(1/τ_max²).
  const reactive::ObjectiveGradient weights(model, {});
  Eigen::VectorXd none;  // no gradient wanted
  auto measures_at = [&](const Eigen::VectorXd& q, const char* when) {
    forward_kinematics(model, data, q);
    frame_jacobian(model, data, scene.robot.tip_frame, J, scene.robot.X_TO.p);
    const double kappa = measures.condition_number(J, T, none);
    metrics[fmt::format("{}_condition_number", when)] =
        std::isfinite(kappa) ? nlohmann::json(kappa) : nullptr;
    metrics[fmt::format("{}_gravity_torque_norm", when)] =
        measures.gravity_torque_norm(model, data, q, weights.gravity_weights(), none);
  };
  measures_at(scene.robot.start, "start");
  measures_at(q_final, "final");
  metrics["start_com_m"] = {c0.x(), c0.y(), c0.z()};
  metrics["final_com_m"] = {c1.x(), c1.y(), c1.z()};
  // How far the operational point moved in the axes the goal leaves free (functional redundancy).
  std::vector<int> free;
  for (int a = 0; a < 6; ++a) {
    if (std::find(scene.goal.axes.begin(), scene.goal.axes.end(), a) == scene.goal.axes.end())
      free.push_back(a);
  }
  if (free.empty()) {
    metrics["free_axes_change"] = nullptr;
  } else {
    double dp = 0.0, dro = 0.0;
    pose_errors(X1, X0, free, R_WT, dp, dro);
    std::string names;
    for (int a : free) {
      if (!names.empty()) names += ',';
      names += axis_name(a);
    }
    metrics["free_axes_change"] = {{"axes", names}, {"position_m", dp}, {"orientation_rad", dro}};
  }
  if (multi) metrics["tasks"] = multi->task_metrics(q_final);
}

}  // namespace nullspace::episode
