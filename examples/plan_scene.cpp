// Plans a scene's motion with nullspace's planner, the way `nullspace plan` does, in a few lines:
// the scene file, the collision space of its known obstacles, a state checker over it, and OMPL.
//
//   plan_scene SCENE.yaml
//
// Prints the plan's duration, its waypoints and the clearance it is certified to keep.
#include <nullspace/models/error.hpp>
#include <nullspace/planning/collision_space_checker.hpp>
#include <nullspace/planning/ik.hpp>
#include <nullspace/planning/planner.hpp>
#include <nullspace/world/collision_checker.hpp>
#include <nullspace/world/collision_space.hpp>
#include <nullspace/world/scene.hpp>

#include <cstdio>
#include <exception>
#include <vector>

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: plan_scene SCENE.yaml\n");
    return 2;
  }
  try {
    const nullspace::Scene scene = nullspace::load_scene(argv[1]);
    const nullspace::CollisionSpace space = nullspace::CollisionSpace::build(scene);
    nullspace::CollisionChecker collision = nullspace::CollisionChecker::for_scene(scene, space);
    nullspace::CollisionSpaceChecker checker(collision);
    nullspace::Planner planner(scene.model, checker);

    // A joint goal as it is; a pose goal through collision-free inverse-kinematics solutions.
    std::vector<Eigen::VectorXd> goals;
    if (scene.goal.kind == nullspace::GoalKind::Joints) {
      goals.push_back(scene.goal.joints);
    } else {
      const nullspace::IkResult ik = nullspace::solve_pose_goal(
          scene.model, nullspace::pose_target(scene), scene.robot.start, &checker, planner.valid_threshold());
      goals = ik.solutions;
    }
    const nullspace::PlanResult r = planner.plan(scene.robot.start, goals);
    if (r.status != nullspace::PlanStatus::Solved) {
      std::printf("%s: %s\n", scene.name.c_str(), r.message.c_str());
      return 3;
    }
    std::printf("%s: planned in %.1f ms, %zu waypoints, %.2f s long, clearance at least %.1f mm\n",
                scene.name.c_str(), 1e3 * r.total_time_s, r.path.size(), r.trajectory.duration(),
                1e3 * r.min_clearance);
    return 0;
  } catch (const nullspace::InputError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
}
