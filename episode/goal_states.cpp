#include "nullspace/episode/goal_states.hpp"

#include <fmt/format.h>

#include "nullspace/models/error.hpp"
#include "nullspace/planning/ik.hpp"
#include "nullspace/world/yaml_reader.hpp"

namespace nullspace::episode {

std::vector<Eigen::VectorXd> goal_states(const Scene& scene, StateChecker& checker, double valid_threshold,
                                         std::uint32_t seed) {
  if (scene.goal.kind == GoalKind::Joints) return {scene.goal.joints};
  const PoseTarget target = pose_target(scene);
  IkOptions io;
  io.seed = seed;
  const IkResult ik = solve_pose_goal(scene.model, target, scene.robot.start, &checker, valid_threshold, io);
  if (!ik.solutions.empty()) return ik.solutions;
  const std::string where = YamlReader(scene.path).where(scene.marks.goal_pose);
  if (ik.converged == 0) {
    throw InputError(
        fmt::format("{}: goal.pose: no inverse-kinematics solution within the tolerances from {} seeds "
                    "(closest: {:.1f} mm, "
                    "{:.3f} rad; expected a reachable pose)",
                    where, io.seeds, 1e3 * ik.best_position_error, ik.best_orientation_error));
  }
  throw InputError(
      fmt::format("{}: goal.pose: every inverse-kinematics solution ({} found) is in collision, e.g. link "
                  "'{}' with {} '{}' "
                  "(distance {:.1f} mm; expected a pose the robot can reach without collision)",
                  where, ik.converged, ik.collision.link, ik.collision.self ? "link" : "obstacle",
                  ik.collision.obstacle, 1e3 * ik.collision.distance));
}

}  // namespace nullspace::episode
