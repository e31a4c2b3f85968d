#include "apps/path_json.hpp"

#include <fmt/format.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "nullspace/models/error.hpp"
#include "nullspace/models/file_bytes.hpp"

namespace nullspace::apps {

namespace {

std::string joint_list(const RobotModel& model) {
  std::string out;
  for (const Joint& j : model.joints()) out += (out.empty() ? "" : ", ") + j.name;
  return out;
}

}  // namespace

JointTrajectory read_path_json(const std::string& path, const RobotModel& model,
                               const Eigen::VectorXd& start) {
  const std::optional<std::string> text = read_file_bytes(path);
  if (!text)
    throw InputError(
        fmt::format("{}: cannot read the file (expected a PATH.json from `nullspace plan`)", path));
  return parse_path_json(*text, path, model, start);
}

JointTrajectory parse_path_json(const std::string& text, const std::string& path, const RobotModel& model,
                                const Eigen::VectorXd& start) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    throw InputError(fmt::format("{}: not valid JSON (byte {})", path, e.byte));
  } catch (const nlohmann::json::exception& e) {  // a number beyond a double's range, say
    throw InputError(fmt::format("{}: not readable JSON: {} (expected a PATH.json from `nullspace plan`)",
                                 path, e.what()));
  }
  const int n = model.dof();
  JointTrajectory traj;
  try {
    traj.joint_names = j.at("joint_names").get<std::vector<std::string>>();
    if (static_cast<int>(traj.joint_names.size()) != n) {
      throw InputError(fmt::format(
          "{}: {} joint names, but robot '{}' has {} actuated joints (expected a path for this robot: {})",
          path, traj.joint_names.size(), model.name(), n, joint_list(model)));
    }
    for (int i = 0; i < n; ++i) {
      if (traj.joint_names[i] != model.joints()[i].name) {
        throw InputError(fmt::format(
            "{}: joint_names[{}] is '{}', but joint {} of robot '{}' is '{}' (expected a "
            "path for this robot: {})",
            path, i, traj.joint_names[i], i, model.name(), model.joints()[i].name, joint_list(model)));
      }
    }
    for (const auto& p : j.at("points")) {
      JointTrajectory::Point point;
      point.t = p.at("t").get<double>();
      const auto q = p.at("q").get<std::vector<double>>();
      const auto qd = p.at("qd").get<std::vector<double>>();
      if (static_cast<int>(q.size()) != n || static_cast<int>(qd.size()) != n) {
        throw InputError(fmt::format("{}: points[{}]: q and qd need {} values", path, traj.points.size(), n));
      }
      point.q = Eigen::Map<const Eigen::VectorXd>(q.data(), n);
      point.qd = Eigen::Map<const Eigen::VectorXd>(qd.data(), n);
      // JSON has no NaN or infinity, but a number beyond the double range reads as one.
      if (!std::isfinite(point.t) || !point.q.allFinite() || !point.qd.allFinite()) {
        throw InputError(
            fmt::format("{}: points[{}]: t, q and qd must be finite numbers (expected values within "
                        "the range of a double)",
                        path, traj.points.size()));
      }
      if (!traj.points.empty() && !(point.t > traj.points.back().t)) {
        throw InputError(
            fmt::format("{}: points[{}]: times must increase strictly", path, traj.points.size()));
      }
      for (int i = 0; i < n; ++i) {
        if (point.q[i] < model.lower_limits()[i] - 1e-9 || point.q[i] > model.upper_limits()[i] + 1e-9) {
          throw InputError(
              fmt::format("{}: points[{}].q[{}] (joint '{}') = {} is outside the limits [{}, {}]", path,
                          traj.points.size(), i, model.joints()[i].name, point.q[i], model.lower_limits()[i],
                          model.upper_limits()[i]));
        }
      }
      traj.points.push_back(point);
    }
  } catch (const nlohmann::json::exception& e) {
    throw InputError(fmt::format("{}: {} (expected the PATH.json keys joint_names, points with t, q, qd)",
                                 path, e.what()));
  }
  if (traj.points.empty()) throw InputError(fmt::format("{}: no points", path));
  const Eigen::VectorXd& q0 = traj.points.front().q;
  for (int i = 0; i < n; ++i) {
    if (!(std::abs(q0[i] - start[i]) <= kPathStartTolerance)) {
      throw InputError(
          fmt::format("{}: points[0].q[{}] (joint '{}') = {}, but the scene's robot.start has {} "
                      "(expected a path that begins at the scene's start, within {})",
                      path, i, model.joints()[i].name, q0[i], start[i], kPathStartTolerance));
    }
  }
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
