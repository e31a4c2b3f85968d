// FlatNearest (planning/flat_nearest_neighbors.hpp), the tree planners' nearest neighbours:
// its answers against a brute-force scan with the state space's own distance and against
// OMPL's GNAT, over random states in several dimensions (tree sizes that leave a block part
// full included, exact ties included), with removals.
#include "nullspace/planning/flat_nearest_neighbors.hpp"

#include <gtest/gtest.h>

#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/datastructures/NearestNeighborsGNAT.h>

#include <algorithm>
#include <memory>
#include <random>
#include <vector>

namespace nullspace::ompl_adapter {
namespace {

namespace ob = ompl::base;

struct Element {
  ob::State* state = nullptr;
};

template <int D>
void check_against_brute_force(std::uint32_t seed) {
  auto space = std::make_shared<ob::RealVectorStateSpace>(D);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  std::uniform_int_distribution<int> grid(-2, 2);  // coarse values: exact ties happen
  auto random_state = [&](bool coarse) {
    ob::State* s = space->allocState();
    double* v = s->as<ob::RealVectorStateSpace::StateType>()->values;
    for (int j = 0; j < D; ++j) v[j] = coarse ? 0.5 * grid(rng) : u(rng);
    return s;
  };
  auto distance = [&](const Element* a, const Element* b) { return space->distance(a->state, b->state); };

  for (const bool coarse : {false, true}) {
    std::vector<std::unique_ptr<Element>> elements;
    typename FlatNearest<D>::template NN<Element*> flat;
    ompl::NearestNeighborsGNAT<Element*> gnat;
    flat.setDistanceFunction(distance);
    gnat.setDistanceFunction(distance);
    std::vector<Element*> in;  // what both hold, in insertion order
    for (int n = 0; n < 203; ++n) {
      elements.push_back(std::make_unique<Element>(Element{random_state(coarse)}));
      flat.add(elements.back().get());
      gnat.add(elements.back().get());
      in.push_back(elements.back().get());
      if (n % 17 == 16) {  // a removal now and then
        Element* gone = in[static_cast<std::size_t>(n) % in.size()];
        ASSERT_TRUE(flat.remove(gone));
        ASSERT_TRUE(gnat.remove(gone));
        ASSERT_FALSE(flat.remove(gone));
        in.erase(std::find(in.begin(), in.end(), gone));
      }
      ASSERT_EQ(flat.size(), in.size());
      Element query{random_state(coarse)};
      // Brute force: the first element of smallest distance.
      std::size_t best = 0;
      for (std::size_t i = 1; i < in.size(); ++i) {
        if (distance(in[i], &query) < distance(in[best], &query)) best = i;
      }
      Element* const got = flat.nearest(&query);
      EXPECT_EQ(got, in[best]) << "D " << D << ", " << in.size() << " elements";
      EXPECT_EQ(distance(got, &query), distance(gnat.nearest(&query), &query));

      // nearestK: the k smallest distances, sorted, the same multiset as GNAT's.
      const std::size_t k = 1 + static_cast<std::size_t>(n) % 9;
      std::vector<Element*> fk, gk;
      flat.nearestK(&query, k, fk);
      gnat.nearestK(&query, k, gk);
      ASSERT_EQ(fk.size(), std::min(k, in.size()));
      ASSERT_EQ(fk.size(), gk.size());
      for (std::size_t i = 0; i < fk.size(); ++i) {
        EXPECT_EQ(distance(fk[i], &query), distance(gk[i], &query));
        if (i > 0) {
          EXPECT_LE(distance(fk[i - 1], &query), distance(fk[i], &query));
        }
      }
      // nearestR: everything within the radius, sorted.
      const double r = 0.5 * distance(in[best], &query) + 1.5;
      std::vector<Element*> fr;
      flat.nearestR(&query, r, fr);
      std::size_t within = 0;
      for (Element* e : in) within += distance(e, &query) <= r ? 1 : 0;
      EXPECT_EQ(fr.size(), within);
      for (std::size_t i = 0; i < fr.size(); ++i) {
        EXPECT_LE(distance(fr[i], &query), r);
        if (i > 0) {
          EXPECT_LE(distance(fr[i - 1], &query), distance(fr[i], &query));
        }
      }
      space->freeState(query.state);
    }
    std::vector<Element*> listed;
    flat.list(listed);
    EXPECT_EQ(listed, in);
    flat.clear();
    EXPECT_EQ(flat.size(), 0u);
    Element query{random_state(coarse)};
    EXPECT_THROW(flat.nearest(&query), ompl::Exception);
    space->freeState(query.state);
    for (auto& e : elements) space->freeState(e->state);
  }
}

TEST(FlatNearest, AgreesWithABruteForceScanAndWithGnat) {
  check_against_brute_force<1>(1);
  check_against_brute_force<2>(2);
  check_against_brute_force<7>(3);
  check_against_brute_force<16>(4);
}

}  // namespace
}  // namespace nullspace::ompl_adapter
