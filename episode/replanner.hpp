// The `replan` strategy's planning side (docs/replanning.md): what the robot has perceived of the
// obstacles the offline plan did not know, whether the rest of the plan now passes too close to
// it, and a new plan from the current state over the known obstacles plus everything perceived.
// The episode's loop (episode.cpp) owns the triggers, the braking and the hand-over; this class
// owns the worlds it plans and checks on.
//
// What "perceived" means, by sensing mode:
// - exact: an obstacle the offline plan did not know (unknown, or known and moving) is perceived
//   once the sensor has given a pair with it (any robot body within the influence distance d_o).
//   From then on its shape counts, at its pose when a world is built.
// - octomap: the voxels of the online map that the known static obstacles do not explain (the
//   map's owner of each voxel tells which obstacle's surface the sensor saw in it), as a point
//   obstacle at the voxels' centres.
// Either way it perceives through the run's sensing faults (set_faults): in exact mode it is given
// the faulted readings; in octomap mode the voxels of an obstacle a missed-obstacle fault hides
// are left out while it does, and nothing new is perceived during a sensor dropout. (The online
// map itself is built from every scan: a dropout or a delay withholds the controller's readings,
// and a replan during one plans over the map as it is.)
// Planning and checking happen outside the control tick: they allocate and take milliseconds, which is
// why the loop brings the robot to rest first (a real system runs them beside the controller).
#pragma once

#include <Eigen/Core>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "nullspace/episode/run_record.hpp"
#include "nullspace/episode/run_settings.hpp"
#include "nullspace/models/types.hpp"
#include "nullspace/planning/planner.hpp"
#include "nullspace/world/scene.hpp"
#include "nullspace/world/simulation.hpp"

namespace nullspace::episode {

/// The loop's replanning rules (episode.cpp; docs/replanning.md).
inline constexpr double kHoldSpeed = 0.1;  // rad/s: braking holds the pose it has once every joint is slower
inline constexpr double kBrakedSpeed = 0.02;          // rad/s: every joint slower: braked, the planner runs
inline constexpr double kReplanTrackingError = 0.05;  // m: tracking error a stall is judged above
inline constexpr double kStallClock =
    0.1;  // s of plan time a running reference must advance per kStallWindow
inline constexpr double kMaxBraking = 2.0;            // s: plan anyway after braking this long
inline constexpr double kReplanBackoff = 1.0;         // s after the first replan, doubled after each
inline constexpr double kMapCheckPeriod = 0.25;       // s: octomap, how often the map is compared
inline constexpr double kReplanTimeSafetyNet = 30.0;  // s of wall clock a replan's solve may take at most

class FaultLayer;

class Replanner {
 public:
  /// `plan_clearance`: the margin the first plan kept (the replans keep the same, capped below
  /// the current state's clearance).
  Replanner(const Scene& scene, const RunSettings& settings, double plan_clearance);
  ~Replanner();
  Replanner(const Replanner&) = delete;
  Replanner& operator=(const Replanner&) = delete;

  /// The run's faults (the episode's FaultLayer, which outlives this): what it hides, this does
  /// not perceive (file comment). Null: none.
  void set_faults(const FaultLayer* faults) { faults_ = faults; }

  /// Exact sensing: notes the obstacles these pairs name (a tick's sensed pairs). Allocation-free.
  void note_pairs(std::span<const ProximityPair> pairs);

  /// Whether what is perceived changed since the last call in a way that can block the plan:
  /// exact sensing, an obstacle perceived for the first time or a perceived moving one come to
  /// rest (allocation-free, every tick); octomap sensing, the number of unexplained voxels of obstacles not
  /// in motion (the caller calls it every kMapCheckPeriod).
  bool perception_changed(const Simulation& sim);

  /// Octomap sensing: voxels of the online map the known static obstacles do not explain.
  long unexplained_voxels(const Simulation& sim) const;

  /// Whether `plan` from time t_from to its end passes closer than the safety distance to a
  /// perceived obstacle that stands still now (ones in motion are left to the reactive layer:
  /// they will have moved). Sampled every `kCheckStep` of the plan's time.
  bool plan_blocked(const JointTrajectory& plan, double t_from, const Simulation& sim);

  /// A new plan from q (at rest) to the scene's goal over the known obstacles plus everything
  /// perceived, every obstacle at its pose now, within settings.replan_time. Fills the event's
  /// status, planning time and perceived count; `trajectory` is set when solved, and `around` to
  /// the perceived static obstacles it was planned around (in octomap mode: the owners of the
  /// voxels), which it clears by its margin (the first plan's, or less where the current state's
  /// clearance capped it).
  void replan(const Eigen::VectorXd& q, const Simulation& sim, std::uint32_t seed, ReplanEvent& event,
              JointTrajectory& trajectory, std::vector<int>& around);

  static constexpr double kCheckStep = 0.01;  // s of plan time between checked states

 private:
  /// The scene's copy the worlds are built on: the known static obstacles (with_known), the
  /// perceived ones as static at their pose now (ones in motion now only if with_moving), start q.
  std::unique_ptr<Scene> perceived_scene(const Simulation& sim, const Eigen::VectorXd& q, bool with_known,
                                         bool with_moving, int& perceived,
                                         std::vector<int>* around = nullptr) const;

  /// Octomap: whether a voxel owned by obstacle `owner` (a scene index) is hidden at t.
  bool hidden(int owner, double t) const;

  const Scene& scene_;
  const RunSettings& settings_;
  double plan_clearance_;
  const FaultLayer* faults_ = nullptr;
  std::vector<char> seen_;     // exact: per obstacle, perceived
  std::vector<char> resting_;  // exact: per perceived moving obstacle, at rest at the last check
  bool fresh_ = false;         // exact: an obstacle perceived since the last check
  long voxels_ = 0;            // octomap: unexplained voxels at the last check
};

}  // namespace nullspace::episode
