// One episode as a library call: a scene and its settings → the plan (global, hybrid) → the
// Bullet simulation with the controller in the loop → the record and its metrics. `nullspace run`,
// `compare` and `study` call it; so can a test or a binding, without the command line. It writes
// no file (apps/run_outputs.hpp writes the time series and plots from the record).
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "nullspace/episode/run_record.hpp"
#include "nullspace/episode/run_settings.hpp"
#include "nullspace/models/types.hpp"
#include "nullspace/reactive/activation.hpp"
#include "nullspace/world/scene.hpp"

namespace nullspace::episode {

/// What a caller may set over the scene's own `control:` and `plan:` sections (each unset field
/// keeps the scene's value). These are `nullspace run`'s flags, and its error messages name them.
struct RunOverrides {
  std::optional<std::string> strategy, controller, avoidance, priority, planner;
  std::optional<std::uint32_t> seed;
  std::optional<double> time_limit, plan_time, model_error;
  std::vector<std::string> faults;  // --fault, in order (added to the settings' own)
};

/// The effective settings of a run: the scene's, then the overrides, checked (an unknown
/// strategy, controller, avoidance or priority, a method the controller does not have, a model
/// error without the dynamic controller, control.path outside `local`: InputError). The
/// avoidance defaults to the controller's first method and is "none" under `global`.
RunSettings resolve_settings(const Scene& scene, const RunOverrides& overrides);

enum class EpisodeStatus {
  Finished,  // simulated to the goal, a protective stop at rest, or the time limit
  NoPlan,    // global or hybrid: the planner found no path within its time; nothing simulated
};

struct Episode {
  EpisodeStatus status = EpisodeStatus::Finished;
  std::string message;   // NoPlan: the planner's reason
  RunSettings settings;  // what ran
  JointTrajectory plan;  // global, hybrid, replan: the first plan tracked (planned, or the given path)
  std::vector<JointTrajectory> replanned;  // replan: the plans solved online, in order (record.replans)
  RunRecord record;                        // every tick
  nlohmann::json metrics;                  // run_metrics plus the multi-task controller's (docs/commands.md)
  bool success() const { return status == EpisodeStatus::Finished && metrics.value("success", false); }
};

/// Runs one episode of `scene` under `settings` (from resolve_settings). `path`: global and hybrid
/// track it instead of planning. With `path_plan_time_s` the path is the plan this scene's own
/// `plan:` section and seed give (as the problem generator computed it), and the run records it
/// as planned (planner, plan_time_s): its metrics are those of a run that planned. The start or the goal in
/// collision or beyond reach for the planner is an InputError naming the scene. Deterministic: the same
/// scene, settings and path give the same record and metrics (but `wall_time_s` and the tick times), in any
/// process and on any thread.
Episode run_episode(const Scene& scene, const RunSettings& settings, const JointTrajectory* path = nullptr,
                    std::optional<double> path_plan_time_s = std::nullopt);

/// Hybrid: the activation of a known static obstacle's pairs, whose clearance the plan keeps at
/// plan_clearance (> 0). On the plan (deviation ‖q − q_ref‖∞ ≤ kPlanDeviationStart) they act only
/// closer than that: d_o = plan_clearance, d_m halfway from it to the safety distance, so λ ramps
/// from 0 there as every pair's does from its d_o. As the joints leave the plan's, up to
/// kPlanDeviationFull, d_o and d_m move linearly to `base`'s (the default ones): an arm that
/// has left the plan's shape, where its clearance no longer holds, avoids them as it avoids the
/// others. Continuous in the deviation; the other fields are `base`'s. The loop widens it so for
/// every avoidance method but impedance, and only while the arm has been pushed off the plan by
/// the avoidance of something the plan did not clear (run_episode): a tracking lag, or the
/// avoidance of the known obstacles themselves, does not widen it.
inline constexpr double kPlanDeviationStart = 0.02;  // rad
inline constexpr double kPlanDeviationFull = 0.12;   // rad
reactive::ActivationParams planned_activation(const reactive::ActivationParams& base, double plan_clearance,
                                              double safety_distance, double deviation);

}  // namespace nullspace::episode
