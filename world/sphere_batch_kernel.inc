// The batch kernels (world/sphere_batch.cpp includes this file twice: in a namespace compiled
// for AVX2, with NULLSPACE_KERNEL_AVX2 set, and in a portable one). Internal to world/.
// NOLINTBEGIN(misc-definitions-in-headers)

// Four doubles in one vector (GCC's vector extensions): one AVX2 register in the AVX2 build of
// the kernels, two SSE2 registers in the portable one. Loads and stores go through memcpy, so
// the work arrays need no particular alignment.
constexpr int L = SphereBatchChecker::kLanes;
typedef double V __attribute__((vector_size(8 * L)));
typedef long long M __attribute__((vector_size(8 * L)));

[[gnu::always_inline]] inline V splat(double x) {
  return V{} + x;
}
[[gnu::always_inline]] inline V load(const double* p) {
  V v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
[[gnu::always_inline]] inline void store(double* p, V v) {
  std::memcpy(p, &v, sizeof v);
}
[[gnu::always_inline]] inline V vabs(V a) {
  return a < 0.0 ? -a : a;
}
[[gnu::always_inline]] inline V vmax0(V a) {
  return a > 0.0 ? a : splat(0.0);
}
[[gnu::always_inline]] inline V vmin(V a, V b) {
  return a < b ? a : b;
}
[[gnu::always_inline]] inline V vmax(V a, V b) {
  return a > b ? a : b;
}
[[gnu::always_inline]] inline V vclamp(V a, double lo, double hi) {
  const V l = a < lo ? splat(lo) : a;
  return l > hi ? splat(hi) : l;
}
// Square roots lane by lane (the file is compiled without errno for them: one instruction).
[[gnu::always_inline]] inline V vsqrt(V a) {
  V r;
  for (int l = 0; l < L; ++l) r[l] = __builtin_sqrt(a[l]);
  return r;
}
// Lane l's flag as bit l (one instruction with AVX).
[[gnu::always_inline]] inline int lane_bits(M m) {
#if NULLSPACE_KERNEL_AVX2
  return _mm256_movemask_pd(reinterpret_cast<__m256d>(m));
#else
  int r = 0;
  for (int l = 0; l < L; ++l) r |= m[l] != 0 ? 1 << l : 0;
  return r;
#endif
}
[[gnu::always_inline]] inline bool any(M m) {
#if NULLSPACE_KERNEL_AVX2
  return _mm256_movemask_pd(reinterpret_cast<__m256d>(m)) != 0;
#else
  long long r = 0;
  for (int l = 0; l < L; ++l) r |= m[l];
  return r != 0;
#endif
}

using Checker = SphereBatchChecker;
using Kernel = SphereBatchChecker::Kernel;

// Point (x, y, z) with an added radius r against a primitive: the lanes whose distance is below
// r + lo and r + hi.
[[gnu::always_inline]] inline void test_point(const Checker::Primitive& o, V x, V y, V z, double r, double lo,
                                              double hi, M& below_lo, M& below_hi) {
  const V dx = x - o.p[0], dy = y - o.p[1], dz = z - o.p[2];
  V d2;
  double s = r;
  if (o.type == 0) {
    d2 = dx * dx + dy * dy + dz * dz;
    s += o.radius;
  } else {
    const V ux = o.R[0] * dx + o.R[1] * dy + o.R[2] * dz;
    const V uy = o.R[3] * dx + o.R[4] * dy + o.R[5] * dz;
    const V uz = o.R[6] * dx + o.R[7] * dy + o.R[8] * dz;
    if (o.type == 1) {
      const V ex = vmax0(vabs(ux) - o.h[0]), ey = vmax0(vabs(uy) - o.h[1]), ez = vmax0(vabs(uz) - o.h[2]);
      d2 = ex * ex + ey * ey + ez * ez;
    } else if (o.type == 2) {
      const V er = vmax0(vsqrt(ux * ux + uy * uy) - o.h[0]), ez = vmax0(vabs(uz) - o.h[2]);
      d2 = er * er + ez * ez;
    } else {
      const V ez = uz - vclamp(uz, -o.h[2], o.h[2]);
      d2 = ux * ux + uy * uy + ez * ez;
      s += o.radius;
    }
  }
  // Below lo implies below hi (lo ≤ hi): most tests end at the first comparison.
  const double sh = s + hi;
  const M near = d2 < sh * sh;
  if (!any(near)) return;
  const double sl = s + lo;
  below_hi |= near;
  below_lo |= d2 < sl * sl;
}

// Signed distance from the points (x, y, z) to a primitive, minus r (the sphere's radius).
[[gnu::always_inline]] inline V point_distance(const Checker::Primitive& o, V x, V y, V z, double r) {
  const V dx = x - o.p[0], dy = y - o.p[1], dz = z - o.p[2];
  if (o.type == 0) return vsqrt(dx * dx + dy * dy + dz * dz) - (o.radius + r);
  const V ux = o.R[0] * dx + o.R[1] * dy + o.R[2] * dz;
  const V uy = o.R[3] * dx + o.R[4] * dy + o.R[5] * dz;
  const V uz = o.R[6] * dx + o.R[7] * dy + o.R[8] * dz;
  if (o.type == 1) {
    const V qx = vabs(ux) - o.h[0], qy = vabs(uy) - o.h[1], qz = vabs(uz) - o.h[2];
    const V ex = vmax0(qx), ey = vmax0(qy), ez = vmax0(qz);
    const V outside = vsqrt(ex * ex + ey * ey + ez * ez);
    const V inside = vmax(qx, vmax(qy, qz));  // −(depth) when every q < 0
    return (inside > 0.0 ? outside : vmin(inside, splat(0.0))) - r;
  }
  if (o.type == 2) {
    const V er = vsqrt(ux * ux + uy * uy) - o.h[0], ez = vabs(uz) - o.h[2];
    const V a = vmax0(er), b = vmax0(ez);
    const V outside = vsqrt(a * a + b * b);
    const V inside = vmax(er, ez);
    return (inside > 0.0 ? outside : inside) - r;
  }
  const V ez = uz - vclamp(uz, -o.h[2], o.h[2]);
  return vsqrt(ux * ux + uy * uy + ez * ez) - (o.radius + r);
}

[[gnu::always_inline]] inline void forward(const Kernel& k) {
  for (int e = 0; e < 12; ++e) store(k.T + L * e, splat(k.root[e]));
  for (int i = 1; i < k.bodies; ++i) {
    const Checker::BodyStep& st = k.steps[i - 1];
    const double* Tp = k.T + 12 * L * st.parent;
    double* Ti = k.T + 12 * L * i;
    V Rp[9];
    for (int e = 0; e < 9; ++e) Rp[e] = load(Tp + L * e);
    // Position first: p_WB = R_WP p_PJ + p_WP (+ R_WP R_PJ axis q for a prismatic joint).
    {
      V p[3];
      for (int r = 0; r < 3; ++r) p[r] = load(Tp + L * (9 + r));
      for (int m = 0; m < 3; ++m) {
        if (st.p[m] == 0.0) continue;
        for (int r = 0; r < 3; ++r) p[r] += Rp[3 * r + m] * st.p[m];
      }
      if (st.kind == Checker::BodyStep::kPrismatic) {
        const V q = load(k.x + L * st.q);
        for (int m = 0; m < 3; ++m) {
          const V d = q * st.S[m];
          for (int r = 0; r < 3; ++r) p[r] += Rp[3 * r + m] * d;
        }
      }
      for (int r = 0; r < 3; ++r) store(Ti + L * (9 + r), p[r]);
    }
    if (st.kind == Checker::BodyStep::kGeneral) {
      // R_PB = A + cos q · C + sin q · S (Rodrigues), then R_WB = R_WP R_PB.
      const V c = load(k.c + L * st.q), s = load(k.s + L * st.q);
      V Rpb[9];
      for (int e = 0; e < 9; ++e) Rpb[e] = st.A[e] + c * st.C[e] + s * st.S[e];
      for (int r = 0; r < 3; ++r) {
        for (int col = 0; col < 3; ++col) {
          store(Ti + L * (3 * r + col),
                Rp[3 * r] * Rpb[col] + Rp[3 * r + 1] * Rpb[3 + col] + Rp[3 * r + 2] * Rpb[6 + col]);
        }
      }
      continue;
    }
    // Rm = R_WP R_PJ: a signed permutation of R_WP's columns, or a product.
    V Rm[9];
    if (st.perm[0] >= 0) {
      for (int col = 0; col < 3; ++col) {
        for (int r = 0; r < 3; ++r) {
          Rm[3 * r + col] = st.sign[col] > 0.0 ? Rp[3 * r + st.perm[col]] : -Rp[3 * r + st.perm[col]];
        }
      }
    } else {
      for (int r = 0; r < 3; ++r) {
        for (int col = 0; col < 3; ++col) {
          Rm[3 * r + col] =
              Rp[3 * r] * st.A[col] + Rp[3 * r + 1] * st.A[3 + col] + Rp[3 * r + 2] * st.A[6 + col];
        }
      }
    }
    if (st.kind == Checker::BodyStep::kPrismatic) {
      for (int e = 0; e < 9; ++e) store(Ti + L * e, Rm[e]);
      continue;
    }
    // A turn by σ q about principal axis K of the joint frame: columns U, W turn, K stays.
    const int K = st.axis, U = (K + 1) % 3, W = (K + 2) % 3;
    const V c = load(k.c + L * st.q), s = st.axis_sign * load(k.s + L * st.q);
    for (int r = 0; r < 3; ++r) {
      const V mu = Rm[3 * r + U], mw = Rm[3 * r + W];
      store(Ti + L * (3 * r + U), c * mu + s * mw);
      store(Ti + L * (3 * r + W), c * mw - s * mu);
      store(Ti + L * (3 * r + K), Rm[3 * r + K]);
    }
  }
}

// World position of a body-frame point c on the body's lanes.
[[gnu::always_inline]] inline void place(const double* T, const double* c, double* out) {
  for (int r = 0; r < 3; ++r) {
    store(out + L * r, load(T + L * (3 * r)) * c[0] + load(T + L * (3 * r + 1)) * c[1] +
                           load(T + L * (3 * r + 2)) * c[2] + load(T + L * (9 + r)));
  }
}

[[gnu::always_inline]] inline void place_spheres(const Kernel& k, int g) {
  if (k.ready[g]) return;
  const Checker::BodySpheres& b = k.groups[g];
  const double* T = k.T + 12 * L * b.body;
  for (int i = b.first; i < b.first + b.count; ++i) place(T, k.spheres[i].c, k.P + 3 * L * i);
  k.ready[g] = 1;
}

// The pairs both kernels visit. World: for each body with spheres and each primitive within
// its reach (nearest first, until `beyond(lower)` says a lower bound on the distance is too far
// to matter), that
// `may_reach(d2, r)` says its bounding ball may come near (d2: squared distance between the
// ball's centre and the primitive's bounding ball's, r: the sum of their radii), and then
// `body_may_reach(primitive, x, y, z, r)` (the body's ball against the primitive itself),
// `sphere(primitive, x, y, z, r)` for each of the body's spheres. Self: for each checked pair of bodies whose
// bounding balls may come near, each sphere of the first that may come near the second's bounding
// ball, `pair(d2, r)` with each sphere of the second. After each body, and each body
// pair, `done()` may end the visit (then it returns true).
template <class Beyond, class MayReach, class BodyMayReach, class SphereTest, class PairTest, class Done>
[[gnu::always_inline]] inline bool visit_pairs(const Kernel& k, Beyond&& beyond, MayReach&& may_reach,
                                               BodyMayReach&& body_may_reach, SphereTest&& sphere,
                                               PairTest&& pair, Done&& done) {
  forward(k);
  std::memset(k.ready, 0, static_cast<std::size_t>(k.num_groups));
  for (int g = 0; g < k.num_groups; ++g) {
    const Checker::BodySpheres& b = k.groups[g];
    double* Gc = k.G + 3 * L * g;
    place(k.T + 12 * L * b.body, b.c, Gc);
    const V gx = load(Gc), gy = load(Gc + L), gz = load(Gc + 2 * L);
    const Checker::Reach* reach = k.reach + b.reach_first;
    for (int n = 0; n < k.num_primitives; ++n) {
      if (k.use_reach && beyond(reach[n].lower)) break;  // this one and the rest are out of reach
      const Checker::Primitive& prim = k.primitives[reach[n].primitive];
      // The bounding balls first: no rotation, most pairs end here.
      const V dx = gx - prim.p[0], dy = gy - prim.p[1], dz = gz - prim.p[2];
      if (!may_reach(dx * dx + dy * dy + dz * dz, b.r + prim.bound)) continue;
      if (!body_may_reach(prim, gx, gy, gz, b.r)) continue;  // the body's ball against the shape
      place_spheres(k, g);
      for (int i = b.first; i < b.first + b.count; ++i) {
        const double* P = k.P + 3 * L * i;
        sphere(prim, load(P), load(P + L), load(P + 2 * L), k.spheres[i].r);
      }
    }
    if (done()) return true;
  }
  for (int p = 0; p < k.num_self_pairs; ++p) {
    const Checker::BodySpheres& a = k.groups[k.self_pairs[p].a];
    const Checker::BodySpheres& b = k.groups[k.self_pairs[p].b];
    const double* Ga = k.G + 3 * L * k.self_pairs[p].a;
    const double* Gb = k.G + 3 * L * k.self_pairs[p].b;
    {
      const V dx = load(Ga) - load(Gb), dy = load(Ga + L) - load(Gb + L),
              dz = load(Ga + 2 * L) - load(Gb + 2 * L);
      if (!may_reach(dx * dx + dy * dy + dz * dz, a.r + b.r)) continue;
    }
    place_spheres(k, k.self_pairs[p].a);
    place_spheres(k, k.self_pairs[p].b);
    const V bx = load(Gb), by = load(Gb + L), bz = load(Gb + 2 * L);
    for (int i = a.first; i < a.first + a.count; ++i) {
      const double* Pi = k.P + 3 * L * i;
      const V xi = load(Pi), yi = load(Pi + L), zi = load(Pi + 2 * L);
      {
        // Sphere i against b's bounding ball, which holds all of b's spheres.
        const V dx = xi - bx, dy = yi - by, dz = zi - bz;
        if (!may_reach(dx * dx + dy * dy + dz * dz, k.spheres[i].r + b.r)) continue;
      }
      for (int j = b.first; j < b.first + b.count; ++j) {
        const double* Pj = k.P + 3 * L * j;
        const V dx = xi - load(Pj), dy = yi - load(Pj + L), dz = zi - load(Pj + 2 * L);
        pair(dx * dx + dy * dy + dz * dz, k.spheres[i].r + k.spheres[j].r);
      }
    }
    if (done()) return true;
  }
  return false;
}

// Bits 0..L−1: the lanes whose clearance is below hi; bits L..2L−1: below lo (as soon as one
// lane is, it returns: the other lanes' bits are then incomplete).
int classify_group(const Kernel& k, double lo, double hi) {
  M below_lo = {}, below_hi = {};
  visit_pairs(
      k, [&](double lower) NULLSPACE_INLINE { return lower >= hi; },
      [&](V d2, double r) NULLSPACE_INLINE { return any(d2 < (r + hi) * (r + hi)); },
      [&](const Checker::Primitive& prim, V x, V y, V z, double r) NULLSPACE_INLINE {
        M unused = {}, reach = {};
        test_point(prim, x, y, z, r, hi, hi, unused, reach);
        return any(reach);
      },
      [&](const Checker::Primitive& prim, V x, V y, V z, double r)
          NULLSPACE_INLINE { test_point(prim, x, y, z, r, lo, hi, below_lo, below_hi); },
      [&](V d2, double r) NULLSPACE_INLINE {
        const M near = d2 < (r + hi) * (r + hi);
        if (!any(near)) return;
        below_hi |= near;
        below_lo |= d2 < (r + lo) * (r + lo);
      },
      [&]() NULLSPACE_INLINE { return any(below_lo); });
  return lane_bits(below_hi | below_lo) | lane_bits(below_lo) << L;
}

// The clearance of each lane, below its cap (in: caps; out: the clearance, or the cap when
// nothing is nearer), with a running best that culls what cannot be nearer. Returns 1 as soon
// as some lane is below stop (the others are then incomplete).
int clearance_group(const Kernel& k, double* best_io, double stop) {
  V best = load(best_io);
  // Balls whose radii sum to r, centres d2 apart squared, may be nearer than best.
  auto may_be_nearer = [&](V d2, double r) NULLSPACE_INLINE {
    const V t = best + r;
    return any((t > 0.0) & (d2 < t * t)) || any(t <= 0.0);
  };
  // Beyond every lane's best (which only falls): the largest best, taken anew at each check.
  auto beyond = [&](double lower) NULLSPACE_INLINE {
    double worst = best[0];
    for (int l = 1; l < L; ++l) worst = worst > best[l] ? worst : best[l];
    return lower >= worst;
  };
  const bool stopped = visit_pairs(
      k, beyond, may_be_nearer,
      [&](const Checker::Primitive& prim, V x, V y, V z, double r)
          NULLSPACE_INLINE { return any(point_distance(prim, x, y, z, r) < best); },
      [&](const Checker::Primitive& prim, V x, V y, V z, double r)
          NULLSPACE_INLINE { best = vmin(best, point_distance(prim, x, y, z, r)); },
      [&](V d2, double r) NULLSPACE_INLINE { best = vmin(best, vsqrt(d2) - r); },
      [&]() NULLSPACE_INLINE { return any(best < stop); });
  store(best_io, best);
  return stopped ? 1 : 0;
}

// NOLINTEND(misc-definitions-in-headers)
