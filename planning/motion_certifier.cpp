#include "nullspace/planning/motion_certifier.hpp"

#include <algorithm>
#include <cmath>

namespace nullspace {
namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
}  // namespace

MotionCertifier::MotionCertifier(StateChecker& checker, const MotionBound& bound, double margin)
    : checker_(checker), bound_(bound), margin_(margin), q_(bound.dof()) {
  batch_q_.reserve(static_cast<std::size_t>(256 * bound.dof()));
  batch_each_.reserve(256);
  gaps_.reserve(1024);
  curve_tau_.reserve(256);
  wave_.reserve(512);
  wave_q_.reserve(static_cast<std::size_t>(512 * bound.dof()));
  wave_caps_.reserve(512);
  wave_c_.reserve(512);
  nodes_.reserve(512);
  order_.reserve(512);
  intervals_.reserve(512);
  next_.reserve(512);
}

MotionCertifier::Decision MotionCertifier::straight_batch(const Eigen::Ref<const Eigen::VectorXd>& a,
                                                          const Eigen::Ref<const Eigen::VectorXd>& b,
                                                          double invalid_below) {
  const int dof = bound_.dof();
  const double length = bound_.distance(a, b);
  if (!(tau_fraction_ * margin_ > 0.0) || !(length < std::numeric_limits<double>::infinity()) ||
      !(batch_spacing_ > 0.0)) {
    return Decision::Unknown;
  }
  if (!(length / batch_spacing_ <= 1 << 14)) return Decision::Unknown;
  const int n0 = std::max(1, static_cast<int>(std::ceil(length / batch_spacing_)));
  const double lo = std::max(0.0, invalid_below);
  double spacing = length / n0;
  nodes_.clear();
  intervals_.clear();
  for (int i = 0; i <= n0; ++i) nodes_.push_back({static_cast<double>(i) / n0, -1.0, -1, false});
  for (int i = 0; i < n0; ++i) intervals_.push_back({i, i + 1});
  // The first level in an order that spreads each group of four over the motion (group k takes
  // nodes k, k + K, k + 2K, k + 3K): a collision anywhere is met in the first groups.
  order_.clear();
  const int K = (n0 + 4) / 4;
  for (int k = 0; k < K; ++k) {
    for (int l = 0; l < 4; ++l) {
      if (l * K + k <= n0) order_.push_back(l * K + k);
    }
  }
  double lb = std::numeric_limits<double>::infinity();
  double tau = tau_fraction_ * margin_;
  for (int level = 0;; ++level) {
    // Each classified configuration must have a clearance ≥ 2τ, as in curve().
    const double h = std::nextafter(std::max({tau + 0.5 * spacing, 2.0 * tau, lo}), kInf);
    // Classify every end of an uncovered interval not yet known to be at least h.
    if (level > 0) {
      order_.clear();
      for (const auto& [i, j] : intervals_) {
        for (const int e : {i, j}) {
          if (nodes_[e].known < h && nodes_[e].queued != level && !nodes_[e].exact) {
            nodes_[e].queued = level;
            order_.push_back(e);
          }
        }
      }
    }
    const int count = static_cast<int>(order_.size());
    if (nodes_.size() > (1u << 16)) {
      ++stats_.batch_undecided;
      --stats_.motions;  // straight() counts it
      return Decision::Unknown;
    }
    batch_q_.resize(static_cast<std::size_t>(count) * static_cast<std::size_t>(dof));
    batch_each_.resize(static_cast<std::size_t>(count));
    for (int k = 0; k < count; ++k) {
      const double u = nodes_[order_[k]].u;
      Eigen::Map<Eigen::VectorXd> q(batch_q_.data() + static_cast<std::ptrdiff_t>(k) * dof, dof);
      if (u == 0.0) {
        q = a;
      } else if (u == 1.0) {
        q = b;
      } else {
        bound_.interpolate(a, b, u, q);
      }
    }
    const BatchVerdict v = checker_.classify(batch_q_.data(), count, lo, h, batch_each_.data());
    if (v == BatchVerdict::Unavailable) return Decision::Unknown;
    if (level == 0) ++stats_.motions;
    stats_.batch_states += count;
    if (v == BatchVerdict::Below) {
      ++stats_.batch_motions;
      return Decision::Invalid;
    }
    for (int k = 0; k < count; ++k) {
      Node& node = nodes_[order_[k]];
      node.known = std::max(node.known, batch_each_[k] == BatchVerdict::Clear ? h : lo);
    }
    // An interval is covered when the balls about its ends reach each other:
    // (c_i − τ) + (c_j − τ) ≥ its length, with c the known lower bounds.
    next_.clear();
    for (const auto& [i, j] : intervals_) {
      const double ki = nodes_[i].known, kj = nodes_[j].known;
      if ((ki >= h && kj >= h) || ki + kj - 2.0 * tau >= spacing) {
        lb = std::min(lb, 0.5 * (ki + kj - spacing));
      } else {
        next_.push_back({i, j});
      }
    }
    if (next_.empty()) break;
    if (spacing <= 2.0 * tau) {
      // h = 2τ covers any interval this short whose ends reach it. An end of the motion below
      // it (a grasp) gets its exact clearance, which sets τ as in straight():
      // τ = fraction · min(margin, c_a, c_b); any other end below 2τ is a configuration
      // curve() refuses too.
      bool measured = false;
      for (const auto& [i, j] : next_) {
        for (const int e : {i, j}) {
          Node& node = nodes_[e];
          if ((node.u != 0.0 && node.u != 1.0) || node.exact) continue;
          node.exact = true;
          measured = true;
          node.known = clearance(node.u == 0.0 ? a : b);
          if (node.known < lo || !(tau_fraction_ * node.known > 0.0)) {
            ++stats_.batch_motions;
            return Decision::Invalid;
          }
          tau = std::min(tau, tau_fraction_ * node.known);
        }
      }
      if (!measured) {
        ++stats_.batch_motions;
        return Decision::Invalid;
      }
      intervals_.swap(next_);
      continue;  // the same intervals, with the ends' exact clearances and τ
    }
    // Halve what is left.
    intervals_.clear();
    for (const auto& [i, j] : next_) {
      const int m = static_cast<int>(nodes_.size());
      nodes_.push_back({0.5 * (nodes_[i].u + nodes_[j].u), -1.0, -1, false});
      intervals_.push_back({i, m});
      intervals_.push_back({m, j});
    }
    spacing *= 0.5;
  }
  ++stats_.batch_motions;
  stats_.lower_bound = std::min(stats_.lower_bound, lb);
  return Decision::Valid;
}

bool MotionCertifier::clearances_along(const double* Q, int n, double stop, double* out) {
  const int dof = bound_.dof();
  for (int first = 0; first < n; first += kAlongGroup) {
    const int m = std::min(kAlongGroup, n - first);
    for (int i = 0; i < m; ++i) {
      double cap = kInf;
      const Eigen::Map<const Eigen::VectorXd> qi(Q + static_cast<std::ptrdiff_t>(first + i) * dof, dof);
      for (int j = std::max(0, first - kAlongGroup); j < first; ++j) {
        const Eigen::Map<const Eigen::VectorXd> qj(Q + static_cast<std::ptrdiff_t>(j) * dof, dof);
        cap = std::min(cap, lipschitz_cap(out[j], bound_.distance(qj, qi)));
      }
      along_caps_[i] = cap;
    }
    if (!clearances(Q + static_cast<std::ptrdiff_t>(first) * dof, m, along_caps_, stop, out + first)) {
      return false;
    }
    for (int i = 0; i < m; ++i) out[first + i] = std::min(out[first + i], along_caps_[i]);
  }
  return true;
}

bool MotionCertifier::straight(const Eigen::Ref<const Eigen::VectorXd>& a,
                               const Eigen::Ref<const Eigen::VectorXd>& b, double c_a, double c_b) {
  const double length = bound_.distance(a, b);
  return curve([&](double u, Eigen::VectorXd& q) { bound_.interpolate(a, b, u / length, q); }, length, c_a,
               c_b);
}

bool MotionCertifier::straight_unwrapped(const Eigen::Ref<const Eigen::VectorXd>& a,
                                         const Eigen::Ref<const Eigen::VectorXd>& b, double c_a, double c_b) {
  const double length = bound_.weighted_norm(b - a);
  return curve([&](double u, Eigen::VectorXd& q) { q = a + (u / length) * (b - a); }, length, c_a, c_b);
}

bool MotionCertifier::straight_prefix(const Eigen::Ref<const Eigen::VectorXd>& a,
                                      const Eigen::Ref<const Eigen::VectorXd>& b, double c_a, double c_b,
                                      double& last_fraction, Eigen::Ref<Eigen::VectorXd> last_q) {
  ++stats_.motions;
  last_fraction = 0.0;
  last_q = a;
  const double length = bound_.distance(a, b);
  const bool end_valid = c_b > 0.0;
  const double tau = 0.5 * std::min({margin_, c_a, end_valid ? c_b : margin_});
  if (!(tau > 0.0)) return false;
  if (!(length > 0.0)) return end_valid;
  // Without a valid end, the whole motion must be covered from a (and then it fails at b).
  const double hi = end_valid ? length - (c_b - tau) : length + tau;
  double lo = c_a - tau;
  while (lo < hi) {
    const double u = std::min(lo, length);
    bound_.interpolate(a, b, u / length, q_);
    const double c = clearance(q_, hi - u + tau);
    if (c < 2.0 * tau) return false;
    last_fraction = u / length;
    last_q = q_;
    if (u >= length) return false;  // reached b, which is not valid
    lo = u + (c - tau);
  }
  if (!end_valid) return false;
  if (tau < stats_.lower_bound) stats_.lower_bound = tau;
  return true;
}

}  // namespace nullspace
