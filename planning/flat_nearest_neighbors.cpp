#include "nullspace/planning/flat_nearest_neighbors.hpp"

#include <cstring>

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define NULLSPACE_FLAT_AVX2 1
#else
#define NULLSPACE_FLAT_AVX2 0
#endif

namespace nullspace::ompl_adapter {
namespace {

// kFlatBlock doubles in one vector (GCC's vector extensions): one AVX2 register in the AVX2
// copy of the scan, two SSE2 registers in the portable one. The sums are those of
// JointStateSpace::distance, dimension after dimension, with no FMA in either copy: both give
// the same bits.
typedef double Block __attribute__((vector_size(8 * kFlatBlock)));

[[gnu::always_inline]] inline void squared(const double* block, int dim, const double* q, Block& acc) {
  acc = Block{};
  for (int j = 0; j < dim; ++j) {
    Block x;
    std::memcpy(&x, block + static_cast<std::ptrdiff_t>(j) * kFlatBlock, sizeof x);
    const Block d = x - q[j];
    acc += d * d;
  }
}

[[gnu::always_inline]] inline std::size_t nearest_body(const double* values, std::size_t blocks, int dim,
                                                       const double* q) {
  double best = __builtin_inf();
  std::size_t best_i = 0;
  const std::size_t stride = static_cast<std::size_t>(dim) * kFlatBlock;
  for (std::size_t b = 0; b < blocks; ++b) {
    Block d2;
    squared(values + b * stride, dim, q, d2);
    const auto nearer = d2 < best;
    bool any = false;
    for (int l = 0; l < kFlatBlock; ++l) any |= nearer[l] != 0;
    if (!any) continue;
    for (int l = 0; l < kFlatBlock; ++l) {
      if (d2[l] < best) {
        best = d2[l];
        best_i = b * kFlatBlock + static_cast<std::size_t>(l);
      }
    }
  }
  return best_i;
}

std::size_t nearest_portable(const double* values, std::size_t blocks, int dim, const double* q) {
  return nearest_body(values, blocks, dim, q);
}

#if NULLSPACE_FLAT_AVX2
__attribute__((target("avx2"))) std::size_t nearest_avx2(const double* values, std::size_t blocks, int dim,
                                                         const double* q) {
  return nearest_body(values, blocks, dim, q);
}
#endif

using NearestScan = std::size_t (*)(const double*, std::size_t, int, const double*);

NearestScan pick_nearest_scan() {
#if NULLSPACE_FLAT_AVX2
  if (__builtin_cpu_supports("avx2")) return nearest_avx2;
#endif
  return nearest_portable;
}

}  // namespace

std::size_t flat_nearest_index(const double* values, std::size_t blocks, int dim, const double* q) {
  static const NearestScan scan = pick_nearest_scan();
  return scan(values, blocks, dim, q);
}

void flat_squared_distances(const double* block, int dim, const double* q, double* d2) {
  Block s;
  squared(block, dim, q, s);
  std::memcpy(d2, &s, sizeof s);
}

}  // namespace nullspace::ompl_adapter
