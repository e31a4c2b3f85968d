// Helpers shared by the tests: where the robots are, random configurations, finite differences.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <random>
#include <string>
#include <system_error>
#include <vector>

#include "nullspace/models/robot_model.hpp"

namespace nullspace::test {

/// Whether this test binary is built with AddressSanitizer (scripts/test --sanitize). Tests whose
/// cost is a long loop of dense reference checks run fewer trials there: the sanitizer build is
/// for memory and undefined-behaviour errors, which a few trials exercise as well as many.
#if defined(__SANITIZE_ADDRESS__)
inline constexpr bool kSanitized = true;
#else
inline constexpr bool kSanitized = false;
#endif


inline std::string source_path(const std::string& rel) { return std::string(NULLSPACE_SOURCE_DIR) + "/" + rel; }
/// The data folders of the repository: the MotionBenchMaker problems with their robot
/// (benchmarks/mbm-panda/) and the real-world URDFs (robots/real/).
inline std::string mbm_path(const std::string& rel) { return source_path("benchmarks/mbm-panda/" + rel); }
inline std::string real_robot_path(const std::string& rel) { return source_path("robots/real/" + rel); }

/// The files of `dir` with extension `ext` (".yaml"), sorted; empty when the folder is missing
/// or unreadable. It never throws: lists of test parameters are built while a test binary
/// registers its tests, which gtest_discover_tests runs at build time, so an exception there
/// would break the build instead of failing a test. The test that needs the files checks the
/// count and reports missing_data(dir).
inline std::vector<std::string> files_in(const std::string& dir, const std::string& ext) {
  std::vector<std::string> out;
  try {
    std::error_code ec;
    for (std::filesystem::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
      if (it->path().extension() == ext) out.push_back(it->path().string());
    }
  } catch (...) {
    out.clear();
  }
  std::sort(out.begin(), out.end());
  return out;
}

/// The 300 MotionBenchMaker problem files, family by family in the given order, each family
/// sorted; empty families when the data folder is missing (see files_in).
inline std::vector<std::string> mbm_problems(const std::vector<std::string>& families = {"bookshelf_small", "box",
                                                                                         "table_pick"}) {
  std::vector<std::string> out;
  for (const auto& f : families) {
    const auto files = files_in(mbm_path(f), ".yaml");
    out.insert(out.end(), files.begin(), files.end());
  }
  return out;
}

/// The failure message of a test whose data folder is missing or incomplete.
inline std::string missing_data(const std::string& dir) {
  std::error_code ec;
  return "test data " + dir + (std::filesystem::is_directory(dir, ec) ? " is incomplete" : " is missing") +
         " (the repository's benchmarks/ and robots/ folders must be checked out with the sources)";
}

/// The robots every model test runs on: the shipped ones and the real-world URDFs.
inline std::vector<std::string> shipped_robots() {
  return {source_path("models/urdf/planar4r.urdf"), source_path("models/urdf/lwr4.urdf"),
          source_path("models/urdf/panda.urdf"), source_path("models/urdf/dual_arm.urdf")};
}
/// A robot for the tests that run on every robot, loaded as `nullspace` loads it except that a
/// collision mesh whose file is missing falls back to the skeleton (ModelOptions::
/// missing_meshes_as_skeleton, a user's robot.missing_meshes: skeleton), so that a robot
/// description added to the list without its meshes still runs the kinematics tests.
inline RobotModel load_robot(const std::string& path) {
  ModelOptions options;
  options.missing_meshes_as_skeleton = true;
  return RobotModel::from_urdf_file(path, options);
}

inline std::vector<std::string> real_robots() {
  return {real_robot_path("iiwa14.urdf"), real_robot_path("panda_arm.urdf"), mbm_path("panda_spherized.urdf")};
}
inline std::vector<std::string> all_robots() {
  auto all = shipped_robots();
  for (const auto& r : real_robots()) all.push_back(r);
  return all;
}

/// A test-name suffix from a robot path: "models/urdf/lwr4.urdf" → "lwr4".
template <typename Info>
std::string robot_test_name(const Info& info) {
  std::string s = info.param.substr(info.param.find_last_of('/') + 1);
  s = s.substr(0, s.find('.'));
  for (char& c : s) {
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  }
  return s;
}

/// A number drawn uniformly from [lo, hi).
inline double uniform(std::mt19937& rng, double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(rng);
}

/// A random rotation (a normalized random quaternion; the identity for a near-zero draw).
inline Eigen::Matrix3d random_rotation(std::mt19937& rng) {
  Eigen::Quaterniond q(uniform(rng, -1, 1), uniform(rng, -1, 1), uniform(rng, -1, 1), uniform(rng, -1, 1));
  if (q.norm() < 1e-3) q = Eigen::Quaterniond::Identity();
  return q.normalized().toRotationMatrix();
}

/// A uniformly random configuration within the joint limits (continuous joints: [−π, π]).
inline Eigen::VectorXd random_configuration(const RobotModel& model, std::mt19937& rng, double shrink = 1.0) {
  Eigen::VectorXd q(model.dof());
  for (int i = 0; i < model.dof(); ++i) {
    double lo = model.lower_limits()[i];
    double hi = model.upper_limits()[i];
    if (!std::isfinite(lo)) lo = -3.14159;
    if (!std::isfinite(hi)) hi = 3.14159;
    const double mid = 0.5 * (lo + hi);
    const double half = 0.5 * (hi - lo) * shrink;
    q[i] = std::uniform_real_distribution<double>(mid - half, mid + half)(rng);
  }
  return q;
}

inline Eigen::VectorXd random_vector(int n, std::mt19937& rng, double scale = 1.0) {
  Eigen::VectorXd v(n);
  for (int i = 0; i < n; ++i) v[i] = std::uniform_real_distribution<double>(-scale, scale)(rng);
  return v;
}

/// ‖a − b‖∞ / max(1, ‖b‖∞): a relative error that tolerates entries near zero.
template <typename A, typename B>
double rel_error(const A& a, const B& b) {
  const double scale = std::max(1.0, b.cwiseAbs().maxCoeff());
  return (a - b).cwiseAbs().maxCoeff() / scale;
}

}  // namespace nullspace::test
