// Certifies joint-space motions with clearances (conservative advancement): a configuration
// whose clearance is c certifies every configuration within d-distance c − τ of it
// (MotionBound), where they all keep a clearance ≥ τ. A motion is valid when such balls,
// centred on checked configurations, cover it. With τ = min(margin, c_a, c_b) / 2 for a motion
// between configurations a and b of clearances c_a and c_b, and every checked configuration
// required to have clearance ≥ 2τ, no robot point moves more than the clearance it has minus
// half the margin between two checks, every step is at least τ long (a bounded number of
// checks) and nothing between checks can be missed. Schwarzer, Saha, Latombe, IEEE T-RO 2005.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

#include "nullspace/planning/motion_bound.hpp"
#include "nullspace/planning/state_checker.hpp"

namespace nullspace {

/// Counters and clearances of the checks a certifier made.
struct CertificateStats {
  std::int64_t motions = 0;  // motions asked about
  std::int64_t checks = 0;   // clearance queries made
  /// Smallest clearance measured at a checked configuration (m), and a guaranteed lower bound
  /// on the clearance of every configuration of the certified motions (m).
  double min_checked = std::numeric_limits<double>::infinity();
  double lower_bound = std::numeric_limits<double>::infinity();
  /// Configurations the batch path classified, and motions it decided on its own.
  std::int64_t batch_states = 0;
  std::int64_t batch_motions = 0;
  std::int64_t batch_undecided = 0;  // motions it left to the exact path (a configuration near)
};

class MotionCertifier {
 public:
  /// margin (m, > 0): the clearance required of checked configurations inside a motion (the
  /// motion's endpoints may have less; see the class comment).
  MotionCertifier(StateChecker& checker, const MotionBound& bound, double margin);

  double margin() const { return margin_; }
  const MotionBound& bound() const { return bound_; }
  StateChecker& checker() { return checker_; }

  /// True if the straight motion a → b (dim dof) is certified free; c_a and c_b are the
  /// endpoints' clearances (they must be > 0 for a motion to be valid).
  bool straight(const Eigen::Ref<const Eigen::VectorXd>& a, const Eigen::Ref<const Eigen::VectorXd>& b,
                double c_a, double c_b);

  /// The same for the straight line a + s (b − a) without wrapping continuous joints (paths
  /// whose coordinates were unwrapped).
  bool straight_unwrapped(const Eigen::Ref<const Eigen::VectorXd>& a,
                          const Eigen::Ref<const Eigen::VectorXd>& b, double c_a, double c_b);

  /// What the batch path concluded about a motion.
  enum class Decision { Valid, Invalid, Unknown };
  /// The batch path of straight(), for checkers that have one (StateChecker::classify): the
  /// certificate of straight() with clearance thresholds instead of clearances, evaluated many
  /// configurations at a time. Configurations a + u (b − a) are classified against a
  /// threshold h = max(τ + Δ/2, 2τ, invalid_below): at the first level evenly, Δ = d(a, b)/n ≤
  /// batch_spacing() apart, in an order that spreads each group of four over the motion. An
  /// interval whose ends are known to have clearances c_i, c_j with (c_i − τ) + (c_j − τ) ≥
  /// its length is covered (every configuration on it keeps a clearance ≥ τ); the others are
  /// halved, Δ and h with them, and their ends classified again, level after level, all of a
  /// level's configurations in one batch. τ is straight()'s, half (the tau fraction of)
  /// min(margin, c_a, c_b): an end of the motion that stays uncovered once Δ ≤ 2τ gets its
  /// exact clearance, and a smaller τ then if it is below the margin. Valid
  /// when every interval is covered; Invalid as soon as a configuration has a clearance <
  /// invalid_below, or < 2τ once Δ ≤ 2τ (which straight() refuses too); Unknown without a
  /// batch path (or past 65536 positions): straight() must decide.
  Decision straight_batch(const Eigen::Ref<const Eigen::VectorXd>& a,
                          const Eigen::Ref<const Eigen::VectorXd>& b, double invalid_below);
  /// The first level's largest spacing (m, in d-units).
  static constexpr double kBatchSpacing = 0.1;
  void set_batch_spacing(double spacing) { batch_spacing_ = spacing; }
  double batch_spacing() const { return batch_spacing_; }

  /// Certifies from a toward b only; c_b ≤ 0 says b is not valid. Returns true if the whole
  /// motion is certified; otherwise false, with last_fraction ∈ [0, 1) the position of the last
  /// checked configuration (at least as clear as the margin asks) and last_q that configuration.
  bool straight_prefix(const Eigen::Ref<const Eigen::VectorXd>& a, const Eigen::Ref<const Eigen::VectorXd>& b,
                       double c_a, double c_b, double& last_fraction, Eigen::Ref<Eigen::VectorXd> last_q);

  /// Certifies a curve q(u), u ∈ [0, length] (length in d-units: the curve's d-length, or a
  /// bound on it, so that d(q(u), q(u')) ≤ |u − u'|). eval(u, q) writes q(u).
  template <typename Eval>
  bool curve(Eval&& eval, double length, double c_start, double c_end) {
    const double ends[2] = {c_start, c_end};
    return curves(
        1, [&](int, double u, Eigen::VectorXd& q) { eval(u, q); }, &length, ends);
  }

  /// curve() for count curves that follow one another: curve k runs from configuration k to
  /// k + 1 of clearances c[k] and c[k + 1] (c has count + 1 entries), u ∈ [0, lengths[k]];
  /// eval(k, u, q) writes q_k(u). The same certificate and checks as one curve() after
  /// another, but every curve's gaps of a wave are measured together (full batches).
  template <typename Eval>
  bool curves(int count, Eval&& eval, const double* lengths, const double* c);

  /// Steps are this fraction (0, 1] of what the certificate allows: smaller steps check more
  /// often and tighten CertificateStats::lower_bound toward the true minimum clearance.
  void set_step_fraction(double f) { step_fraction_ = f; }
  /// With capped queries (the default) the checker may skip pairs farther than the motion
  /// needs; without, every clearance is exact and the lower bound is tight.
  void set_capped_queries(bool on) { cap_queries_ = on; }
  /// τ as a fraction of min(margin, c_a, c_b) (default ½). A re-check of a motion certified
  /// with ½ always passes with ¼: every configuration on it keeps the clearance ¼ asks of
  /// checked ones.
  void set_tau_fraction(double f) { tau_fraction_ = f; }

  const CertificateStats& stats() const { return stats_; }
  void reset_stats() { stats_ = CertificateStats{}; }

  /// Clearances of n configurations at once (StateChecker::clearances), with the counters;
  /// false if one is below stop.
  bool clearances(const double* Q, int n, const double* caps, double stop, double* out) {
    stats_.checks += n;
    const bool ok = checker_.clearances(Q, n, caps, stop, out);
    if (ok) {
      for (int i = 0; i < n; ++i) stats_.min_checked = std::min(stats_.min_checked, out[i]);
    }
    return ok;
  }

  /// Exact clearances of n configurations of Q (dof values each) that follow one another
  /// closely, such as the points of a sampled curve, into out; false if one is below stop.
  /// Each group of kAlongGroup is asked with caps from the group before it: the clearance is
  /// 1-Lipschitz in d (MotionBound), so c_j + d(q_j, q_i) bounds q_i's from above, an exact
  /// checker returns the same values as without caps, and it can skip every pair farther
  /// than that. Each result is at most its cap (a checker that is conservative rather than
  /// exact may return less than it would uncapped: still a lower bound).
  bool clearances_along(const double* Q, int n, double stop, double* out);
  /// Configurations per query of clearances_along (a batch's lanes).
  static constexpr int kAlongGroup = 4;

  /// Clearance query that updates the counters.
  double clearance(const Eigen::Ref<const Eigen::VectorXd>& q,
                   double cap = std::numeric_limits<double>::infinity()) {
    ++stats_.checks;
    const double c = checker_.clearance(q, cap);
    if (c < stats_.min_checked) stats_.min_checked = c;
    return c;
  }

 private:
  StateChecker& checker_;
  const MotionBound& bound_;
  double margin_;
  double step_fraction_ = 1.0;
  double tau_fraction_ = 0.5;
  bool cap_queries_ = true;
  double batch_spacing_ = kBatchSpacing;
  Eigen::VectorXd q_;
  // The batch path's work: its configurations one after another and their verdicts, the
  // positions on the motion with the clearance known of each, the intervals between them.
  struct Node {
    double u;      // position on the motion, [0, 1]
    double known;  // lower bound on its clearance (−1: not classified)
    int queued;    // level at which it was last queued
    bool exact;    // known is its exact clearance (an end of the motion)
  };
  std::vector<double> batch_q_;
  std::vector<BatchVerdict> batch_each_;
  std::vector<Node> nodes_;
  std::vector<int> order_;
  std::vector<std::pair<int, int>> intervals_, next_;
  struct Gap {
    double u0, c0, u1, c1;
    int curve;
  };
  std::vector<Gap> gaps_;
  std::vector<double> curve_tau_;  // curves(): each curve's τ
  // A wave of curve(): the gaps it measures (and where), their configurations, caps, clearances.
  struct WaveItem {
    std::size_t gap;
    double u;
  };
  std::vector<WaveItem> wave_;
  std::vector<double> wave_q_, wave_caps_, wave_c_;
  double along_caps_[kAlongGroup] = {};
  CertificateStats stats_;
  // An upper bound on the clearance of a configuration d away from one whose clearance is
  // (at most) c, with a margin for rounding.
  static double lipschitz_cap(double c, double d) {
    const double cap = c + d;
    return cap + 1e-9 * (1.0 + std::abs(cap));
  }
};

template <typename Eval>
bool MotionCertifier::curves(int count, Eval&& eval, const double* lengths, const double* c) {
  // Gaps between checked positions, breadth first (a collision in the middle is found early).
  // A position u checked with clearance c covers [u − (c − τ), u + (c − τ)]; clearance is
  // 1-Lipschitz in u, so between checked u₁ < u₂ it is at least (c₁ + c₂ − (u₂ − u₁)) / 2.
  // Every gap queued so far is one wave: the midpoints of its uncovered gaps are measured
  // together (StateChecker::clearances), in the order one at a time would take them.
  const int dof = bound_.dof();
  gaps_.clear();
  curve_tau_.resize(static_cast<std::size_t>(count));
  double lb = std::numeric_limits<double>::infinity();
  for (int k = 0; k < count; ++k) {
    ++stats_.motions;
    const double tau = tau_fraction_ * std::min({margin_, c[k], c[k + 1]});
    if (!(tau > 0.0)) return false;
    curve_tau_[k] = tau;
    if (lengths[k] > 0.0) {
      gaps_.push_back({0.0, c[k], lengths[k], c[k + 1], k});
    } else {
      lb = std::min(lb, std::min(c[k], c[k + 1]));
    }
  }
  for (std::size_t head = 0; head < gaps_.size();) {
    const std::size_t end = gaps_.size();
    wave_.clear();
    wave_q_.clear();
    wave_caps_.clear();
    double stop = std::numeric_limits<double>::infinity();
    for (; head < end; ++head) {
      const Gap& g = gaps_[head];
      const double tau = curve_tau_[g.curve];
      const double reach = step_fraction_ * ((g.c0 - tau) + (g.c1 - tau));
      if (g.u1 - g.u0 <= reach) {
        lb = std::min(lb, 0.5 * (g.c0 + g.c1 - (g.u1 - g.u0)));
        continue;
      }
      const double lo = g.u0 + step_fraction_ * (g.c0 - tau), hi = g.u1 - step_fraction_ * (g.c1 - tau);
      const double u = 0.5 * (lo + hi);
      eval(g.curve, u, q_);
      wave_q_.insert(wave_q_.end(), q_.data(), q_.data() + dof);
      // Enough clearance to cover the whole gap ends it; beyond that nothing is needed. Exact
      // queries are capped by what the ends allow (1-Lipschitz), which changes no value.
      wave_caps_.push_back(cap_queries_
                               ? std::max(2.0 * tau, 0.5 * (hi - lo) / step_fraction_ + tau)
                               : std::min(lipschitz_cap(g.c0, u - g.u0), lipschitz_cap(g.c1, g.u1 - u)));
      wave_.push_back({head, u});
      stop = std::min(stop, 2.0 * tau);
    }
    if (wave_.empty()) break;
    const int m = static_cast<int>(wave_.size());
    wave_c_.resize(static_cast<std::size_t>(m));
    // Each configuration needs 2τ of its own curve: the batch may stop below the smallest.
    if (!clearances(wave_q_.data(), m, wave_caps_.data(), stop, wave_c_.data())) return false;
    for (int w = 0; w < m; ++w) {
      const Gap g = gaps_[wave_[w].gap];
      const double u = wave_[w].u, cw = std::min(wave_c_[w], wave_caps_[w]);
      if (cw < 2.0 * curve_tau_[g.curve]) return false;
      gaps_.push_back({g.u0, g.c0, u, cw, g.curve});
      gaps_.push_back({u, cw, g.u1, g.c1, g.curve});
    }
  }
  stats_.lower_bound = std::min(stats_.lower_bound, lb);
  return true;
}

}  // namespace nullspace
