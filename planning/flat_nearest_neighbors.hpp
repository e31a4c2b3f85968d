// Nearest neighbours for the tree planners by a scan of flat joint values (internal to
// planning/, like ompl_adapter.hpp).
#pragma once

#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/datastructures/NearestNeighbors.h>
#include <ompl/util/Exception.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <memory>
#include <utility>
#include <vector>

namespace nullspace::ompl_adapter {

/// The scans of FlatNearest (flat_nearest_neighbors.cpp; AVX2 where the CPU has it). Values are
/// stored kFlatBlock elements at a time, dimension by dimension: element b kFlatBlock + l's
/// value j at values[(b dim + j) kFlatBlock + l].
inline constexpr int kFlatBlock = 4;
/// The index of the element nearest q among blocks · kFlatBlock (the first of equals).
std::size_t flat_nearest_index(const double* values, std::size_t blocks, int dim, const double* q);
/// The squared distances from q of one block's elements.
void flat_squared_distances(const double* block, int dim, const double* q, double* d2);

/// OMPL's NearestNeighbors for elements that hold a D-dimensional real-vector state
/// (`element->state`, as the motions of OMPL's RRT and RRTConnect do), in a space whose
/// distance is the plain Euclidean one (JointStateSpace without a continuous joint). The
/// values are kept kBlock elements at a time, dimension by dimension, and every query scans
/// them all: for the trees of a fast plan (tens to thousands of nodes in 7-D) this is cheaper
/// than GNAT's pruning, whose distance calls through a std::function and a virtual state
/// space cost more than the scan of the whole block they save. Squared distances are summed in
/// the order JointStateSpace::distance sums them, so the nearest element is the one its
/// distance ranks first (ties go to the element added first). The distance function the
/// planner sets is kept for the planner's own use (getDistanceFunction); the scans do not call it.
template <int D>
struct FlatNearest {
  static_assert(D >= 1);

  template <typename T>
  class NN final : public ompl::NearestNeighbors<T> {
   public:
    static constexpr int kBlock = kFlatBlock;

    bool reportsSortedResults() const override { return true; }

    void clear() override {
      data_.clear();
      values_.clear();
    }

    void add(const T& element) override {
      const std::size_t i = data_.size();
      if (i % kBlock == 0) values_.resize(values_.size() + D * kBlock, kPad);
      const double* q = state_values(element);
      double* block = values_.data() + (i / kBlock) * D * kBlock + i % kBlock;
      for (int j = 0; j < D; ++j) block[j * kBlock] = q[j];
      data_.push_back(element);
    }

    bool remove(const T& element) override {
      const auto it = std::find(data_.begin(), data_.end(), element);
      if (it == data_.end()) return false;
      std::vector<T> rest(data_.begin(), it);
      rest.insert(rest.end(), it + 1, data_.end());
      clear();
      for (const T& e : rest) add(e);
      return true;
    }

    T nearest(const T& element) const override {
      if (data_.empty()) throw ompl::Exception("No elements found in nearest neighbors data structure");
      return data_[flat_nearest_index(values_.data(), values_.size() / (D * kBlock), D,
                                      state_values(element))];
    }

    void nearestK(const T& element, std::size_t k, std::vector<T>& out) const override {
      out.clear();
      if (k == 0 || data_.empty()) return;
      ranked(element, std::numeric_limits<double>::infinity(), out);
      if (out.size() > k) out.resize(k);
    }

    void nearestR(const T& element, double radius, std::vector<T>& out) const override {
      out.clear();
      if (!(radius >= 0.0)) return;
      ranked(element, radius * radius, out);
    }

    std::size_t size() const override { return data_.size(); }

    void list(std::vector<T>& out) const override { out = data_; }

   private:
    // Padding lanes sit this far in every dimension: their squared distance stays finite and
    // larger than any real one.
    static constexpr double kPad = 1e100;

    static const double* state_values(const T& element) {
      return element->state->template as<ompl::base::RealVectorStateSpace::StateType>()->values;
    }

    // Every element within squared distance r2, nearest first (ties by insertion order).
    void ranked(const T& element, double r2, std::vector<T>& out) const {
      const double* q = state_values(element);
      std::vector<std::pair<double, std::size_t>> hits;
      const std::size_t blocks = values_.size() / (D * kBlock);
      for (std::size_t b = 0; b < blocks; ++b) {
        double d2[kBlock];
        flat_squared_distances(values_.data() + b * D * kBlock, D, q, d2);
        for (int l = 0; l < kBlock; ++l) {
          const std::size_t i = b * kBlock + l;
          if (i < data_.size() && d2[l] <= r2) hits.emplace_back(d2[l], i);
        }
      }
      std::sort(hits.begin(), hits.end());
      out.reserve(hits.size());
      for (const auto& [d2, i] : hits) out.push_back(data_[i]);
    }

    std::vector<T> data_;
    std::vector<double> values_;  // block b, dimension j, lane l at [(b D + j) kBlock + l]
  };
};

/// A tree planner of OMPL (RRT, RRTConnect: those with setNearestNeighbors) whose trees are
/// FlatNearest<D>'s, installed when the planner is set up.
template <class Planner, int D>
class WithFlatNearest final : public Planner {
 public:
  using Planner::Planner;
  void setup() override {
    if (installed_) {
      Planner::setup();
      return;
    }
    installed_ = true;
    // It clears the planner, makes the trees and calls setup() again: the branch above.
    this->template setNearestNeighbors<FlatNearest<D>::template NN>();
  }

 private:
  bool installed_ = false;
};

/// The largest dimension FlatNearest is instantiated for.
inline constexpr int kFlatNearestMaxDof = 16;

/// make() of WithFlatNearest<Planner, dof> for 1 ≤ dof ≤ kFlatNearestMaxDof; null otherwise.
template <class Planner, int D = 1, typename... Args>
std::shared_ptr<Planner> make_with_flat_nearest(int dof, const Args&... args) {
  if constexpr (D > kFlatNearestMaxDof) {
    return nullptr;
  } else {
    if (dof == D) return std::make_shared<WithFlatNearest<Planner, D>>(args...);
    return make_with_flat_nearest<Planner, D + 1>(dof, args...);
  }
}

}  // namespace nullspace::ompl_adapter
