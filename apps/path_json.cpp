#include "apps/path_json.hpp"

#include <fmt/format.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "nullspace/models/error.hpp"

namespace nullspace::apps {

JointTrajectory read_path_json(const std::string& path, const RobotModel& model) {
  std::ifstream in(path);
  if (!in) throw InputError(fmt::format("{}: cannot read the file (expected a PATH.json from `nullspace plan`)", path));
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const nlohmann::json::parse_error& e) {
    throw InputError(fmt::format("{}: not valid JSON (byte {})", path, e.byte));
  }
  const int n = model.dof();
  JointTrajectory traj;
  try {
    traj.joint_names = j.at("joint_names").get<std::vector<std::string>>();
    if (static_cast<int>(traj.joint_names.size()) != n) {
      throw InputError(fmt::format("{}: {} joint names, expected {} (the robot's actuated joints)", path,
                                   traj.joint_names.size(), n));
    }
    for (int i = 0; i < n; ++i) {
      if (traj.joint_names[i] != model.joints()[i].name) {
        throw InputError(fmt::format("{}: joint_names[{}] is '{}', expected '{}'", path, i, traj.joint_names[i],
                                     model.joints()[i].name));
      }
    }
    for (const auto& p : j.at("points")) {
      JointTrajectory::Point point;
      point.t = p.at("t").get<double>();
      const auto q = p.at("q").get<std::vector<double>>();
      const auto qd = p.at("qd").get<std::vector<double>>();
      if (static_cast<int>(q.size()) != n || static_cast<int>(qd.size()) != n) {
        throw InputError(fmt::format("{}: point {}: q and qd need {} values", path, traj.points.size(), n));
      }
      point.q = Eigen::Map<const Eigen::VectorXd>(q.data(), n);
      point.qd = Eigen::Map<const Eigen::VectorXd>(qd.data(), n);
      if (!traj.points.empty() && !(point.t > traj.points.back().t)) {
        throw InputError(fmt::format("{}: point {}: times must increase strictly", path, traj.points.size()));
      }
      for (int i = 0; i < n; ++i) {
        if (point.q[i] < model.lower_limits()[i] - 1e-9 || point.q[i] > model.upper_limits()[i] + 1e-9) {
          throw InputError(fmt::format("{}: point {}: q[{}] = {} is outside the limits of joint '{}'", path,
                                       traj.points.size(), i, point.q[i], model.joints()[i].name));
        }
      }
      traj.points.push_back(point);
    }
  } catch (const nlohmann::json::exception& e) {
    throw InputError(fmt::format("{}: {} (expected the PATH.json keys joint_names, points with t, q, qd)", path, e.what()));
  }
  if (traj.points.empty()) throw InputError(fmt::format("{}: no points", path));
  return traj;
}

void write_path_json(const std::string& path, const JointTrajectory& trajectory, const std::string& planner,
                     double plan_time_s, std::uint32_t seed, double min_clearance_m) {
  nlohmann::json j;
  j["joint_names"] = trajectory.joint_names;
  j["points"] = nlohmann::json::array();
  for (const auto& p : trajectory.points) {
    j["points"].push_back({{"t", p.t},
                           {"q", std::vector<double>(p.q.data(), p.q.data() + p.q.size())},
                           {"qd", std::vector<double>(p.qd.data(), p.qd.data() + p.qd.size())}});
  }
  j["planner"] = planner;
  j["plan_time_s"] = plan_time_s;
  j["seed"] = seed;
  j["min_clearance_m"] = min_clearance_m >= 0 ? nlohmann::json(min_clearance_m) : nlohmann::json(nullptr);
  std::ofstream out(path);
  out << j.dump(1) << "\n";
}

}  // namespace nullspace::apps
