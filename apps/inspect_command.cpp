// nullspace inspect URDF [--tip LINK] [--q v,v,...] [--axes x,y,...] [--meshes hull|skeleton]
//                  [--missing-meshes error|skeleton] [--sphere-budget N] [--convex-parts N]
//                  [--self-collisions SAMPLES] [--seed S] [--write-srdf FILE] [--json]
#include <fmt/format.h>

#include <Eigen/SVD>
#include <cmath>
#include <iostream>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>

#include "apps/cli_util.hpp"
#include "apps/commands.hpp"
#include "nullspace/episode/run_settings.hpp"
#include "nullspace/models/dynamics.hpp"
#include "nullspace/models/error.hpp"
#include "nullspace/models/kinematics.hpp"
#include "nullspace/world/collision_checker.hpp"
#include "nullspace/world/self_collision_matrix.hpp"

namespace nullspace::apps {
namespace {

struct InspectOptions {
  std::string urdf;
  std::string tip;
  std::string q;
  std::string axes = "x,y,z,rx,ry,rz";
  std::string meshes = "hull";
  std::string missing_meshes = "error";
  int sphere_budget = ModelOptions{}.sphere_budget;
  int convex_parts = ModelOptions{}.convex_parts;
  int self_collisions = 0;  // samples; 0: not sampled (unless --write-srdf)
  std::uint64_t seed = 1;
  std::string write_srdf;
  bool json = false;
};

nlohmann::json matrix_json(const SelfCollisionMatrix& m) {
  nlohmann::json pairs = nlohmann::json::array();
  for (const SelfCollisionPair& p : m.pairs) {
    pairs.push_back({{"link1", p.link1},
                     {"link2", p.link2},
                     {"verdict", to_string(p.verdict)},
                     {"contacts", p.contacts},
                     {"min_distance", std::isfinite(p.min_distance) ? nlohmann::json(p.min_distance)
                                                                    : nlohmann::json(nullptr)}});
  }
  return {{"samples", m.sampling.samples},
          {"seed", m.sampling.seed},
          {"always_fraction", m.sampling.always_fraction},
          {"never_margin", m.sampling.never_margin},
          {"pairs", pairs}};
}

void print_matrix(const SelfCollisionMatrix& m) {
  std::cout << fmt::format(
      "self-collision pairs ({} random configurations, seed {}): {} checked; left out: {} adjacent, "
      "{} in contact at the reference, {} always in contact, {} never within {:g} mm\n",
      m.sampling.samples, m.sampling.seed, m.count(SelfPairVerdict::Checked),
      m.count(SelfPairVerdict::Adjacent), m.count(SelfPairVerdict::Default), m.count(SelfPairVerdict::Always),
      m.count(SelfPairVerdict::Never), 1e3 * m.sampling.never_margin);
  for (const SelfCollisionPair& p : m.pairs) {
    if (p.verdict == SelfPairVerdict::Adjacent) continue;
    std::cout << fmt::format("  {:<24} {:<24} {:<8} {:>6} contacts, closest {:.1f} mm\n", p.link1, p.link2,
                             to_string(p.verdict), p.contacts, 1e3 * p.min_distance);
  }
}

double shape_volume(const CollisionShape& s) {
  switch (s.type) {
    case CollisionShape::Type::Sphere:
      return 4.0 / 3.0 * M_PI * std::pow(s.radius, 3);
    case CollisionShape::Type::Capsule:
      return M_PI * s.radius * s.radius * (s.length + 4.0 / 3.0 * s.radius);
    case CollisionShape::Type::Box:
      return 8.0 * s.half_extents.prod();
    case CollisionShape::Type::Hull:
      return s.hull->volume;
  }
  return 0.0;
}

nlohmann::json number_or_null(double x) {
  return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr);
}

template <typename M>
nlohmann::json rows(const M& m) {
  nlohmann::json out = nlohmann::json::array();
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    nlohmann::json row = nlohmann::json::array();
    for (Eigen::Index c = 0; c < m.cols(); ++c) row.push_back(number_or_null(m(r, c)));
    out.push_back(row);
  }
  return out;
}

int run_inspect(const InspectOptions& opt) {
  ModelOptions model_options;
  model_options.meshes =
      opt.meshes == "skeleton" ? ModelOptions::Meshes::Skeleton : ModelOptions::Meshes::Hull;
  model_options.missing_meshes_as_skeleton = opt.missing_meshes == "skeleton";
  model_options.sphere_budget = opt.sphere_budget;
  model_options.convex_parts = opt.convex_parts;
  if (!opt.write_srdf.empty()) check_output_file(opt.write_srdf, "--write-srdf");
  const RobotModel model = RobotModel::from_urdf_file(opt.urdf, model_options);
  const int n = model.dof();
  // The collision geometry, one entry per shape in model order.
  nlohmann::json geometry = nlohmann::json::array();
  for (const CollisionShape& s : model.collision_shapes()) {
    nlohmann::json g{{"link", model.frames()[s.frame].name},
                     {"kind", std::string(to_string(s.type))},
                     {"generated", s.generated},
                     {"volume", shape_volume(s)},
                     {"bounding_radius", bounding_radius(s)}};
    if (s.type == CollisionShape::Type::Hull) {
      g["source"] = s.hull->source;
      g["part"] = s.hull->part;
      g["parts"] = s.hull->parts;
      g["triangles"] = s.hull->mesh_triangles;
      g["hull_vertices"] = s.hull->vertices.size();
      g["hull_faces"] = s.hull->normals.size();
      g["spheres"] = s.hull->spheres.size();
      g["cover_excess"] = s.hull->cover_excess;
    } else {
      g["radius"] = s.radius;
      if (s.type == CollisionShape::Type::Capsule) g["length"] = s.length;
      if (s.type == CollisionShape::Type::Box) {
        g["size"] = {2 * s.half_extents.x(), 2 * s.half_extents.y(), 2 * s.half_extents.z()};
      }
    }
    geometry.push_back(g);
  }
  int tip = -1;
  if (!opt.tip.empty()) {
    tip = model.frame_index(opt.tip);
    if (tip < 0) {
      throw InputError(fmt::format("{}: --tip: no link named '{}' (expected one of: {})", opt.urdf, opt.tip,
                                   link_names(model)));
    }
  } else {
    tip = model.default_tip_frame();
    if (tip < 0) {
      throw InputError(fmt::format("{}: the robot has several end links, choose one with --tip (one of: {})",
                                   opt.urdf, link_names(model)));
    }
  }
  const Eigen::VectorXd q =
      opt.q.empty() ? reference_configuration(model) : parse_configuration(opt.q, model, "--q");
  const std::vector<int> axes = parse_axes(opt.axes, "--axes");
  // After every argument is checked: sampling may take a while.
  std::optional<SelfCollisionMatrix> matrix;
  if (opt.self_collisions > 0 || !opt.write_srdf.empty()) {
    SelfCollisionSampling sampling;
    if (opt.self_collisions > 0) sampling.samples = opt.self_collisions;
    sampling.seed = opt.seed;
    matrix = sample_self_collisions(model, sampling);
  }

  RobotData data(model);
  forward_kinematics(model, data, q);
  const Transform X_WT = frame_pose(model, data, tip);
  Matrix6Xd J(6, n);
  frame_jacobian(model, data, tip, J);
  const Eigen::MatrixXd H = mass_matrix(model, data, q);
  const Eigen::VectorXd g = gravity_torque(model, data, q);

  Eigen::MatrixXd Js(axes.size(), n);
  for (std::size_t r = 0; r < axes.size(); ++r) Js.row(r) = J.row(axes[r]);
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(Js);
  const Eigen::VectorXd sigma = svd.singularValues();
  const long rank_dim = std::min<long>(Js.rows(), n);
  double manipulability = 0.0;
  double condition = std::numeric_limits<double>::infinity();
  if (rank_dim > 0 && Js.rows() <= n) {
    manipulability = std::sqrt(std::max(0.0, (Js * Js.transpose()).determinant()));
  }
  if (rank_dim > 0 && sigma[rank_dim - 1] > 1e-12 * std::max(1.0, sigma[0]))
    condition = sigma[0] / sigma[rank_dim - 1];

  if (!opt.write_srdf.empty())
    write_file_atomically(opt.write_srdf, "--write-srdf", srdf_disable_collisions(*matrix, model.name()));
  if (opt.json) {
    nlohmann::json out;
    out["robot"] = model.name();
    out["dof"] = n;
    out["joints"] = nlohmann::json::array();
    for (const Joint& j : model.joints()) {
      out["joints"].push_back({{"name", j.name},
                               {"type", std::string(to_string(j.type))},
                               {"lower", number_or_null(j.lower)},
                               {"upper", number_or_null(j.upper)},
                               {"velocity", number_or_null(j.velocity)},
                               {"effort", number_or_null(j.effort)}});
    }
    out["tip"] = model.frames()[tip].name;
    out["q"] = std::vector<double>(q.data(), q.data() + n);
    out["tip_position"] = {X_WT.p.x(), X_WT.p.y(), X_WT.p.z()};
    out["tip_rotation"] = rows(X_WT.R);
    out["jacobian"] = rows(J);
    out["mass_matrix"] = rows(H);
    out["gravity_torque"] = std::vector<double>(g.data(), g.data() + n);
    out["axes"] = opt.axes;
    out["manipulability"] = manipulability;
    out["condition_number"] = number_or_null(condition);
    out["collision"] = geometry;
    if (matrix) out["self_collisions"] = matrix_json(*matrix);
    out["warnings"] = model.warnings();
    std::cout << episode::json_text(out, 2) << "\n";
    return kExitOk;
  }

  for (const auto& w : model.warnings()) std::cerr << "warning: " << w << "\n";
  std::cout << fmt::format("robot {} ({}): {} DOF, {} bodies, {} collision shapes, mass {:.3f} kg\n",
                           model.name(), opt.urdf, n, model.num_bodies(), model.collision_shapes().size(),
                           model.total_mass());
  std::cout << fmt::format("  {:<3} {:<24} {:<10} {:>9} {:>9} {:>9} {:>9}\n", "#", "joint", "type", "lower",
                           "upper", "velocity", "effort");
  for (int i = 0; i < n; ++i) {
    const Joint& j = model.joints()[i];
    std::cout << fmt::format("  {:<3} {:<24} {:<10} {:>9.4f} {:>9.4f} {:>9.3f} {:>9.2f}\n", i, j.name,
                             to_string(j.type), j.lower, j.upper, j.velocity, j.effort);
  }
  std::cout << "collision geometry:\n";
  for (const nlohmann::json& shape : geometry) {
    std::string what;
    if (shape["kind"] == "hull") {
      what = fmt::format(
          "{} triangles, hull of {} vertices and {} faces, {} spheres reaching {:.1f} mm beyond it",
          shape["triangles"].get<int>(), shape["hull_vertices"].get<int>(), shape["hull_faces"].get<int>(),
          shape["spheres"].get<int>(), 1e3 * shape["cover_excess"].get<double>());
      if (shape["parts"].get<int>() > 1) {
        what = fmt::format("part {} of {} (concave mesh): ", shape["part"].get<int>() + 1,
                           shape["parts"].get<int>()) +
               what;
      }
    } else if (shape["kind"] == "box") {
      what = fmt::format("size [{:.4f}] m", fmt::join(shape["size"].get<std::vector<double>>(), ", "));
    } else {
      what = fmt::format("radius {:.4f} m", shape["radius"].get<double>());
      if (shape.contains("length")) what += fmt::format(", length {:.4f} m", shape["length"].get<double>());
    }
    std::cout << fmt::format("  {:<24} {:<8}{} {:.3e} m³  {}\n", shape["link"].get<std::string>(),
                             shape["kind"].get<std::string>(),
                             shape["generated"].get<bool>() ? " (skeleton)" : "",
                             shape["volume"].get<double>(), what);
  }
  if (matrix) print_matrix(*matrix);
  if (!opt.write_srdf.empty()) {
    std::cout << fmt::format("wrote {}: {} disabled pairs (give it to a scene as robot.srdf)\n",
                             opt.write_srdf, matrix->disabled().size());
  }
  const Eigen::Vector3d rpy = rpy_from_rotation(X_WT.R);
  std::cout << fmt::format("at q = [{:.4f}]\n", fmt::join(q.data(), q.data() + n, ", "));
  std::cout << fmt::format("  tip {}: xyz [{:.4f}, {:.4f}, {:.4f}] m, rpy [{:.4f}, {:.4f}, {:.4f}] rad\n",
                           model.frames()[tip].name, X_WT.p.x(), X_WT.p.y(), X_WT.p.z(), rpy.x(), rpy.y(),
                           rpy.z());
  std::cout << fmt::format("  manipulability {:.6g}, condition number {:.6g} (axes {})\n", manipulability,
                           condition, opt.axes);
  std::cout << fmt::format("  gravity torque [{:.4f}] N·m\n", fmt::join(g.data(), g.data() + n, ", "));
  return kExitOk;
}

}  // namespace

Command add_inspect_command(CLI::App& app) {
  auto opt = std::make_shared<InspectOptions>();
  CLI::App* cmd = app.add_subcommand("inspect",
                                     "Summarize a robot: joints and limits; at q the tip pose, Jacobian, "
                                     "mass matrix, gravity torque, manipulability and condition number");
  cmd->add_option("urdf", opt->urdf, "URDF file")->required();
  cmd->add_option("--tip", opt->tip, "link of the operational point (default: the unique end link)");
  cmd->add_option("--q", opt->q,
                  "joint positions, comma-separated, one per actuated joint in URDF order "
                  "(default: 0, or the middle of the range where 0 is outside the limits)");
  cmd->add_option("--axes", opt->axes,
                  "task components for manipulability and condition number, of x,y,z,rx,ry,rz "
                  "(default: all six)");
  cmd->add_option("--meshes", opt->meshes,
                  "collision meshes as their convex hulls, or capsules along the link skeleton")
      ->check(CLI::IsMember({"hull", "skeleton"}));
  cmd->add_option("--missing-meshes", opt->missing_meshes,
                  "a collision mesh whose file is not found: an error, or the link skeleton with a warning")
      ->check(CLI::IsMember({"error", "skeleton"}));
  cmd->add_option("--sphere-budget", opt->sphere_budget,
                  "spheres per collision mesh in its conservative cover")
      ->check(CLI::Range(1, 1000));
  cmd->add_option("--convex-parts", opt->convex_parts,
                  "at most this many convex hulls per concave collision mesh (1: one hull per mesh)")
      ->check(CLI::Range(1, 64));
  cmd->add_option("--self-collisions", opt->self_collisions,
                  "sample the self-collision matrix over this many random configurations: which link pairs "
                  "are adjacent, in contact at the reference, always or never in contact")
      ->check(CLI::Range(1, 10000000));
  cmd->add_option("--seed", opt->seed, "seed of the self-collision samples (default 1)")
      ->check(seed_number());
  cmd->add_option("--write-srdf", opt->write_srdf,
                  "write the pairs left out as an SRDF (MoveIt's <disable_collisions>) to this file "
                  "(samples: --self-collisions, default 10000)");
  cmd->add_flag("--json", opt->json, "machine-readable output (keys as in docs/commands.md)");
  return [opt] { return run_inspect(*opt); };
}

}  // namespace nullspace::apps
