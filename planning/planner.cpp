#include "nullspace/planning/planner.hpp"

#include <fmt/format.h>
#include <ompl/base/OptimizationObjective.h>
#include <ompl/base/ProblemDefinition.h>
#include <ompl/base/goals/GoalState.h>
#include <ompl/base/goals/GoalStates.h>
#include <ompl/base/objectives/PathLengthOptimizationObjective.h>
#include <ompl/base/objectives/StateCostIntegralObjective.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <mutex>
#include <random>
#include <stdexcept>

#include "nullspace/planning/ompl_adapter.hpp"

namespace nullspace {
namespace {

namespace ob = ompl::base;
namespace og = ompl::geometric;
using Clock = std::chrono::steady_clock;

// CPU time of the calling thread, s (planning time without the other processes' share).
double thread_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// OMPL's messages: warnings and errors to standard error, the rest dropped.
class OmplMessages : public ompl::msg::OutputHandler {
 public:
  void log(const std::string& text, ompl::msg::LogLevel level, const char*, int) override {
    if (level >= ompl::msg::LOG_WARN) std::fprintf(stderr, "ompl: %s\n", text.c_str());
  }
};

void route_ompl_messages() {
  static std::once_flag once;
  std::call_once(once, [] {
    static OmplMessages handler;
    ompl::msg::useOutputHandler(&handler);
    ompl::msg::setLogLevel(ompl::msg::LOG_WARN);
  });
}

// Cost 1 / (clearance + 1 cm) per unit length: with the path length, prefers clear paths.
class InverseClearanceObjective : public ob::StateCostIntegralObjective {
 public:
  explicit InverseClearanceObjective(const ob::SpaceInformationPtr& si)
      : ob::StateCostIntegralObjective(si, false) {}
  ob::Cost stateCost(const ob::State* s) const override {
    return ob::Cost(1.0 / (std::max(0.0, si_->getStateValidityChecker()->clearance(s)) + 0.01));
  }
};

bool within_limits(const RobotModel& model, const Eigen::VectorXd& q) {
  for (int i = 0; i < model.dof(); ++i) {
    if (!std::isfinite(q[i])) return false;
    if (model.joints()[i].bounded() &&
        (q[i] < model.lower_limits()[i] - 1e-9 || q[i] > model.upper_limits()[i] + 1e-9))
      return false;
  }
  return true;
}

std::string describe(const ClosestPair& p) {
  if (p.link.empty()) return "no pair reported";
  return fmt::format("link '{}' {} '{}' (distance {:.4f} m)", p.link,
                     p.self ? "against link" : "against obstacle", p.obstacle, p.distance);
}

double path_length(const std::vector<Eigen::VectorXd>& path, const MotionBound& bound) {
  double len = 0.0;
  Eigen::VectorXd d(bound.dof());
  for (std::size_t i = 1; i < path.size(); ++i) {
    bound.difference(path[i - 1], path[i], d);
    len += d.norm();
  }
  return len;
}

}  // namespace

const std::vector<std::string>& planner_names() {
  static const std::vector<std::string> names = {"rrtconnect", "rrt", "rrtstar", "informedrrtstar",
                                                 "bitstar",    "prm", "prmstar", "lazyprm",
                                                 "kpiece",     "est"};
  return names;
}

namespace {

/// Certifies the timed trajectory as a tracker follows it: the cubic Hermite curve through each
/// pair of consecutive points (t, q, q̇), which leaves the blended path by a little. Per joint
/// q'(s) = A s² + B s + C on s ∈ [0, 1], so max |q'_j| is at an end or at the vertex, and
/// Σ_j r_j max |q'_j| bounds how fast any robot point moves per unit s.
bool certify_timed(MotionCertifier& certifier, const MotionBound& bound, const JointTrajectory& trajectory,
                   double threshold) {
  const auto& points = trajectory.points;
  if (points.empty()) return false;
  // Every point's exact clearance first.
  const int n = bound.dof();
  std::vector<double> all(points.size() * static_cast<std::size_t>(n));
  for (std::size_t i = 0; i < points.size(); ++i) {
    Eigen::Map<Eigen::VectorXd>(all.data() + i * static_cast<std::size_t>(n), n) = points[i].q;
  }
  std::vector<double> c(points.size());
  if (!certifier.clearances_along(all.data(), static_cast<int>(points.size()), threshold, c.data())) {
    return false;
  }
  // Each segment's d-length bound, then every segment's gaps together.
  const int count = static_cast<int>(points.size()) - 1;
  std::vector<double> rate(static_cast<std::size_t>(std::max(count, 0)), 0.0);
  for (int i = 0; i < count; ++i) {
    const JointTrajectory::Point& a = points[i];
    const JointTrajectory::Point& b = points[i + 1];
    const double h = b.t - a.t;
    for (int j = 0; j < n; ++j) {
      const double dq = a.q[j] - b.q[j];
      const double A = 6.0 * dq + 3.0 * h * (a.qd[j] + b.qd[j]);
      const double B = -6.0 * dq - h * (4.0 * a.qd[j] + 2.0 * b.qd[j]);
      const double C = h * a.qd[j];
      double peak = std::max(std::abs(C), std::abs(A + B + C));
      if (A != 0.0) {
        const double s = -B / (2.0 * A);
        if (s > 0.0 && s < 1.0) peak = std::max(peak, std::abs((A * s + B) * s + C));
      }
      rate[i] += bound.radii()[j] * peak;
    }
  }
  const auto at = [&](int i, double u, Eigen::VectorXd& q) {
    const JointTrajectory::Point& a = points[i];
    const JointTrajectory::Point& b = points[i + 1];
    const double h = b.t - a.t;
    const double s = std::clamp(u / rate[i], 0.0, 1.0);
    const double h00 = (2 * s - 3) * s * s + 1, h10 = ((s - 2) * s + 1) * s, h01 = (3 - 2 * s) * s * s,
                 h11 = (s - 1) * s * s;
    q = h00 * a.q + (h10 * h) * a.qd + h01 * b.q + (h11 * h) * b.qd;
  };
  return certifier.curves(count, at, rate.data(), c.data());
}

/// Certifies each piece of the blended path; a failing arc gets a four times smaller blend at
/// its corner, a failing line at the corners next to it. False if every piece passed.
bool blend_less_where_uncertified(MotionCertifier& certifier, const BlendedPath& blended, double threshold,
                                  std::vector<double>& deviation) {
  const MotionBound& bound = certifier.bound();
  const int n = bound.dof();
  const auto& pieces = blended.pieces();
  const int count = static_cast<int>(pieces.size());
  if (count == 0) return false;
  // The exact clearances of the pieces' ends (each piece starts where the last one ended).
  std::vector<double> ends(static_cast<std::size_t>(count + 1) * n);
  for (int k = 0; k < count; ++k) {
    blended.position(k, pieces[k].s0, Eigen::Map<Eigen::VectorXd>(ends.data() + k * n, n));
  }
  blended.position(count - 1, pieces[count - 1].s0 + pieces[count - 1].length,
                   Eigen::Map<Eigen::VectorXd>(ends.data() + count * n, n));
  std::vector<double> c(static_cast<std::size_t>(count + 1));
  certifier.clearances_along(ends.data(), count + 1, -std::numeric_limits<double>::infinity(), c.data());
  bool failed = false;
  for (int k = 0; k < count; ++k) {
    const auto& piece = pieces[k];
    const Eigen::Map<const Eigen::VectorXd> qa(ends.data() + k * n, n), qb(ends.data() + (k + 1) * n, n);
    bool piece_ok = c[k] >= threshold && c[k + 1] >= threshold;
    if (piece_ok && !piece.arc) {
      piece_ok = certifier.straight_unwrapped(qa, qb, c[k], c[k + 1]);
    } else if (piece_ok) {
      // d-length per unit arc length: Σ_j r_j |q'_j| ≤ Σ_j r_j √(u_j² + w_j²).
      double rate = 0.0;
      for (int j = 0; j < n; ++j) rate += bound.radii()[j] * std::hypot(piece.u[j], piece.w[j]);
      piece_ok =
          certifier.curve([&](double u, Eigen::VectorXd& q) { blended.position(k, piece.s0 + u / rate, q); },
                          rate * piece.length, c[k], c[k + 1]);
    }
    if (piece_ok) continue;
    failed = true;
    for (int m : {k - 1, k, k + 1}) {
      if (m < 0 || m >= count || !pieces[m].arc) continue;
      if (m != k && piece.arc) continue;
      deviation[blended.waypoint_source()[pieces[m].corner]] *= 0.25;
    }
  }
  return failed;
}

}  // namespace

void smooth_corners(std::vector<Eigen::VectorXd>& path, int passes, const MotionBound& bound,
                    const MotionCheck& certified) {
  if (path.size() < 3) return;
  const int n = bound.dof();
  Eigen::VectorXd left(n), right(n), mid(n), d(n);
  std::vector<Eigen::VectorXd> finer;
  for (int pass = 0; pass < passes; ++pass) {
    finer.clear();
    finer.reserve(2 * path.size() - 1);
    for (std::size_t i = 0; i + 1 < path.size(); ++i) {
      finer.push_back(path[i]);
      bound.interpolate(path[i], path[i + 1], 0.5, mid);
      finer.push_back(mid);
    }
    finer.push_back(path.back());
    path.swap(finer);
    int moved = 0;
    for (std::size_t i = 2; i + 1 < path.size(); i += 2) {
      bound.interpolate(path[i - 1], path[i], 0.5, left);
      bound.interpolate(path[i], path[i + 1], 0.5, right);
      bound.interpolate(left, right, 0.5, mid);
      if (!certified(path[i - 1], mid) || !certified(mid, path[i + 1])) continue;
      bound.difference(path[i], mid, d);
      if (d.norm() > std::numeric_limits<double>::epsilon()) {
        path[i] = mid;
        ++moved;
      }
    }
    if (moved == 0) break;
  }
}

bool is_optimizing_planner(const std::string& name) {
  return name == "rrtstar" || name == "informedrrtstar" || name == "bitstar" || name == "prmstar";
}

bool seed_ompl(std::uint32_t seed) {
  static std::mutex mutex;
  static bool done = false;
  std::lock_guard<std::mutex> lock(mutex);
  if (done) return false;
  done = true;
  route_ompl_messages();
  ompl::RNG::setSeed(seed == 0 ? 1 : seed);
  return true;
}

std::string_view to_string(PlanStatus status) {
  switch (status) {
    case PlanStatus::Solved:
      return "solved";
    case PlanStatus::NotFound:
      return "not found";
    case PlanStatus::InvalidStart:
      return "invalid start";
    case PlanStatus::InvalidGoal:
      return "invalid goal";
  }
  return "?";
}

Planner::Planner(const RobotModel& model, StateChecker& checker, PlannerOptions options)
    : model_(model), checker_(checker), options_(std::move(options)), bound_(model) {
  const auto& names = planner_names();
  if (std::find(names.begin(), names.end(), options_.planner) == names.end()) {
    throw std::invalid_argument("Planner: unknown planner '" + options_.planner + "'");
  }
  if (checker_.dof() != model_.dof()) throw std::invalid_argument("Planner: checker and model DOF differ");
  if (options_.timing.velocity.size() == 0) {
    const TimingOptions defaults = default_timing(model_);
    options_.timing.velocity = defaults.velocity;
    options_.timing.acceleration = defaults.acceleration;
  }
}

double Planner::valid_threshold() const {
  return std::max(checker_.margin(), kMinStateClearance);
}

namespace {

// The certifier's counters, added to the plan's totals at the end of each stage.
class CheckTally {
 public:
  CheckTally(MotionCertifier& certifier, PlanResult& result) : certifier_(certifier), result_(result) {}
  /// The counters since the last drain (then reset), added to the totals.
  CertificateStats drain() {
    const CertificateStats s = certifier_.stats();
    checks_ += s.checks;
    result_.batch_states += s.batch_states;
    result_.batch_motions += s.batch_motions;
    result_.batch_undecided += s.batch_undecided;
    certifier_.reset_stats();
    return s;
  }
  std::int64_t checks() const { return checks_; }

 private:
  MotionCertifier& certifier_;
  PlanResult& result_;
  std::int64_t checks_ = 0;
};

// The indices of the valid goals; none, with the result's status and message set, when the
// start is invalid or no goal is valid.
std::vector<int> valid_goals(const RobotModel& model, StateChecker& checker, double threshold,
                             const Eigen::VectorXd& start, const std::vector<Eigen::VectorXd>& goals,
                             PlanResult& result) {
  const int n = model.dof();
  if (start.size() != n || !within_limits(model, start)) {
    result.status = PlanStatus::InvalidStart;
    result.message = "the start is outside the joint limits";
    return {};
  }
  if (checker.clearance(start) < threshold) {
    result.status = PlanStatus::InvalidStart;
    result.collision = checker.closest_pair(start);
    result.message = fmt::format("the start is in collision: {}", describe(result.collision));
    return {};
  }
  std::vector<int> valid;
  for (std::size_t i = 0; i < goals.size(); ++i) {
    if (goals[i].size() != n || !within_limits(model, goals[i])) continue;
    if (checker.clearance(goals[i]) >= threshold) valid.push_back(static_cast<int>(i));
  }
  if (!valid.empty()) return valid;
  result.status = PlanStatus::InvalidGoal;
  if (goals.empty()) {
    result.message = "no goal configuration";
  } else if (goals.front().size() != n || !within_limits(model, goals.front())) {
    result.message = "the goal is outside the joint limits";
  } else {
    result.collision = checker.closest_pair(goals.front());
    result.message = fmt::format("the goal is in collision: {}", describe(result.collision));
  }
  return {};
}

// Path length, or with the optimizing planners and the clearance objective, length plus a
// tenth of the inverse clearance. Feasibility planners stop at their first solution;
// optimizing ones use the budget.
ob::OptimizationObjectivePtr make_objective(const ob::SpaceInformationPtr& si,
                                            const PlannerOptions& options) {
  ob::OptimizationObjectivePtr objective;
  const bool optimizing = is_optimizing_planner(options.planner);
  if (optimizing && options.objective == PlanObjective::Clearance) {
    auto multi = std::make_shared<ob::MultiOptimizationObjective>(si);
    multi->addObjective(std::make_shared<ob::PathLengthOptimizationObjective>(si), 1.0);
    multi->addObjective(std::make_shared<InverseClearanceObjective>(si), 0.1);
    objective = multi;
  } else {
    objective = std::make_shared<ob::PathLengthOptimizationObjective>(si);
  }
  objective->setCostThreshold(optimizing ? ob::Cost(0.0) : objective->infiniteCost());
  return objective;
}

// Random shortcuts (our own draws, so that they repeat for a seed), then every waypoint whose
// neighbours see each other dropped. Every new segment is a motion certified(a, b) accepted.
void shortcut(std::vector<Eigen::VectorXd>& path, const MotionBound& bound, std::uint32_t seed, int attempts,
              const MotionCheck& certified) {
  const int n = bound.dof();
  std::mt19937 rng(seed);
  Eigen::VectorXd d(n), q1(n), q2(n);
  std::vector<double> cumulative;
  for (int attempt = 0; attempt < attempts && path.size() > 2; ++attempt) {
    cumulative.assign(path.size(), 0.0);
    for (std::size_t i = 1; i < path.size(); ++i) {
      bound.difference(path[i - 1], path[i], d);
      cumulative[i] = cumulative[i - 1] + d.norm();
    }
    std::uniform_real_distribution<double> pick(0.0, cumulative.back());
    double t1 = pick(rng), t2 = pick(rng);
    if (t1 > t2) std::swap(t1, t2);
    auto locate = [&](double t, Eigen::VectorXd& q) {
      const std::size_t k = std::min<std::size_t>(
          std::upper_bound(cumulative.begin(), cumulative.end(), t) - cumulative.begin(), path.size() - 1);
      const double len = cumulative[k] - cumulative[k - 1];
      bound.interpolate(path[k - 1], path[k], len > 0 ? (t - cumulative[k - 1]) / len : 0.0, q);
      return k;  // q lies on segment k − 1 → k
    };
    const std::size_t k1 = locate(t1, q1), k2 = locate(t2, q2);
    if (k1 == k2) continue;
    bound.difference(q1, q2, d);
    if (d.norm() >= t2 - t1 - 1e-9) continue;
    if (!certified(q1, q2)) continue;
    std::vector<Eigen::VectorXd> shorter(path.begin(), path.begin() + k1);
    shorter.push_back(q1);
    shorter.push_back(q2);
    shorter.insert(shorter.end(), path.begin() + k2, path.end());
    path = std::move(shorter);
  }
  for (std::size_t i = 1; i + 1 < path.size();) {
    if (certified(path[i - 1], path[i + 1])) {
      path.erase(path.begin() + i);
    } else {
      ++i;
    }
  }
}

// The path with its continuous joints unwrapped: each waypoint is the last one plus the
// shorter way to it.
std::vector<Eigen::VectorXd> unwrap(const std::vector<Eigen::VectorXd>& path, const MotionBound& bound) {
  std::vector<Eigen::VectorXd> unwrapped{path.front()};
  Eigen::VectorXd d(bound.dof());
  for (std::size_t i = 1; i < path.size(); ++i) {
    bound.difference(path[i - 1], path[i], d);
    unwrapped.push_back(unwrapped.back() + d);
  }
  return unwrapped;
}

// Blends the unwrapped path, times it and certifies the timed trajectory as a tracker
// interpolates it (so that min_clearance bounds what is executed, not only the blended curve it
// samples). Up to four attempts, each blending less where the last one failed; the last is the
// certified polyline itself. True when `trajectory` is certified; `final_stats` are the last
// attempt's counters.
bool time_certified(MotionCertifier& certifier, CheckTally& tally,
                    const std::vector<Eigen::VectorXd>& unwrapped, const TimingOptions& timing,
                    const std::vector<std::string>& names, double threshold, JointTrajectory& trajectory,
                    CertificateStats& final_stats) {
  std::vector<double> deviation(unwrapped.size(), timing.blend_deviation);
  deviation.front() = deviation.back() = 0.0;
  constexpr int kAttempts = 4;
  bool ok = false;
  for (int attempt = 0; attempt < kAttempts && !ok; ++attempt) {
    if (attempt == kAttempts - 1) std::fill(deviation.begin(), deviation.end(), 0.0);
    const BlendedPath blended(unwrapped, deviation);
    // Exact clearances, half the steps and a quarter of the τ of the planner's checks: the
    // straight pieces lie on motions certified already and always pass; the lower bound is tight.
    tally.drain();
    certifier.set_capped_queries(false);
    certifier.set_step_fraction(0.5);
    certifier.set_tau_fraction(0.25);
    trajectory = time_parameterize(blended, timing, names);
    ok = certify_timed(certifier, certifier.bound(), trajectory, threshold);
    // Where it failed: blend less at the corner of a failing arc, or at the corners next to a
    // failing line; if the blended curve passes everywhere, blend less everywhere.
    if (!ok && !blend_less_where_uncertified(certifier, blended, threshold, deviation)) {
      for (double& d : deviation) d *= 0.25;
    }
    final_stats = tally.drain();
    certifier.set_capped_queries(true);
    certifier.set_step_fraction(1.0);
    certifier.set_tau_fraction(0.5);
  }
  return ok;
}

}  // namespace

PlanResult Planner::plan(const Eigen::VectorXd& start, const std::vector<Eigen::VectorXd>& goals) {
  const auto t_total = Clock::now();
  const double cpu_total = thread_cpu_seconds();
  seed_ompl(options_.seed);
  route_ompl_messages();
  const int n = model_.dof();
  PlanResult result;
  result.planner = options_.planner;
  // Every return after planning began: the total wall and CPU times, then the result.
  auto finish = [&]() -> PlanResult {
    result.total_time_s = seconds_since(t_total);
    result.total_cpu_s = thread_cpu_seconds() - cpu_total;
    return result;
  };
  const double threshold = valid_threshold();
  const std::vector<int> goal_indices = valid_goals(model_, checker_, threshold, start, goals, result);
  if (goal_indices.empty()) return result;
  MotionCertifier certifier(checker_, bound_, std::max(options_.motion_margin, threshold));
  CheckTally tally(certifier, result);

  // The OMPL problem.
  auto space = std::make_shared<ompl_adapter::JointStateSpace>(model_, options_.seed);
  auto si = std::make_shared<ob::SpaceInformation>(space);
  ompl_adapter::CheckContext context(certifier, threshold);
  si->setStateValidityChecker(std::make_shared<ompl_adapter::ValidityChecker>(si, context));
  si->setMotionValidator(std::make_shared<ompl_adapter::CertifiedMotionValidator>(si, context));
  si->setup();
  auto pdef = std::make_shared<ob::ProblemDefinition>(si);
  {
    ob::ScopedState<> s(space);
    ompl_adapter::values(s.get(), n) = start;
    pdef->addStartState(s);
    auto goal_states = std::make_shared<ob::GoalStates>(si);
    for (int i : goal_indices) {
      ob::ScopedState<> g(space);
      ompl_adapter::values(g.get(), n) = goals[i];
      goal_states->addState(g);
    }
    pdef->setGoal(goal_states);
  }
  pdef->setOptimizationObjective(make_objective(si, options_));
  ob::PlannerPtr planner = ompl_adapter::make_planner(options_.planner, si, options_.range);
  planner->setProblemDefinition(pdef);
  planner->setup();

  // The solve.
  const auto t_plan = Clock::now();
  const double cpu_plan = thread_cpu_seconds();
  ob::PlannerTerminationCondition ptc = ob::timedPlannerTerminationCondition(options_.time);
  long iterations = 0;
  if (options_.max_iterations > 0) {
    ptc = ob::plannerOrTerminationCondition(
        ptc, ob::PlannerTerminationCondition([&] { return ++iterations > options_.max_iterations; }));
  }
  const ob::PlannerStatus status = planner->solve(ptc);
  result.plan_time_s = seconds_since(t_plan);
  result.plan_cpu_s = thread_cpu_seconds() - cpu_plan;
  tally.drain();
  result.plan_checks = tally.checks();
  result.plan_batch_states = result.batch_states;
  if (status != ob::PlannerStatus::EXACT_SOLUTION || !pdef->hasExactSolution()) {
    result.status = PlanStatus::NotFound;
    if (status == ob::PlannerStatus::APPROXIMATE_SOLUTION || pdef->hasApproximateSolution()) {
      result.approximate_distance = pdef->getSolutionDifference();
      result.message =
          fmt::format("no plan found in {:.3g} s; the closest approach ended {:.3f} rad from the goal",
                      options_.time, result.approximate_distance);
    } else {
      result.message = fmt::format("no plan found in {:.3g} s ({})", options_.time, status.asString());
    }
    tally.drain();
    result.clearance_checks = tally.checks();
    return finish();
  }
  auto* solution = pdef->getSolutionPath()->as<og::PathGeometric>();
  for (std::size_t i = 0; i < solution->getStateCount(); ++i) {
    result.raw_path.emplace_back(ompl_adapter::values(solution->getState(i), n));
  }
  for (int i : goal_indices) {
    if ((goals[i] - result.raw_path.back()).norm() < 1e-9) result.goal = i;
  }

  // Shortcuts and B-spline smoothing. Every segment of the result is certified by construction:
  // the planner's edges, straight parts of them, and motions certified on the way.
  const auto t_simplify = Clock::now();
  const double cpu_simplify = thread_cpu_seconds();
  const MotionCheck certified = [&](const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
    return context.motion(a.data(), b.data());
  };
  result.path = result.raw_path;
  shortcut(result.path, bound_, options_.seed, options_.shortcut_attempts, certified);
  if (options_.smoothing_steps > 0) smooth_corners(result.path, options_.smoothing_steps, bound_, certified);
  result.path_length = path_length(result.path, bound_);
  result.simplify_time_s = seconds_since(t_simplify);
  result.simplify_cpu_s = thread_cpu_seconds() - cpu_simplify;
  tally.drain();
  result.simplify_checks = tally.checks() - result.plan_checks;

  // Continuous joints unwrapped, then blended, timed and certified.
  const auto t_param = Clock::now();
  const double cpu_param = thread_cpu_seconds();
  std::vector<std::string> names;
  for (const Joint& j : model_.joints()) names.push_back(j.name);
  CertificateStats final_stats;
  const bool ok = time_certified(certifier, tally, unwrap(result.path, bound_), options_.timing, names,
                                 threshold, result.trajectory, final_stats);
  result.clearance_checks = tally.checks();
  result.parameterize_time_s = seconds_since(t_param);
  result.parameterize_cpu_s = thread_cpu_seconds() - cpu_param;
  if (!ok) {
    result.status = PlanStatus::NotFound;
    result.message = "the timed path failed the motion re-check";
    return finish();
  }
  result.status = PlanStatus::Solved;
  result.min_clearance = final_stats.lower_bound;
  result.min_checked_clearance = final_stats.min_checked;
  result.message = fmt::format("{}: path of {} waypoints, {:.3f} rad, {:.2f} s", options_.planner,
                               result.path.size(), result.path_length, result.trajectory.duration());
  return finish();
}

}  // namespace nullspace
