#include "nullspace/world/sphere_batch.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

#include "nullspace/models/sincos.hpp"

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#include <immintrin.h>
#endif

namespace nullspace {

// The kernel's view of one batch: the checker's data and the group's work arrays.
struct SphereBatchChecker::Kernel {
  const SphereBatchChecker::BodyStep* steps;
  int bodies;
  const double* root;
  const SphereBatchChecker::Sphere* spheres;
  const SphereBatchChecker::BodySpheres* groups;
  int num_groups;
  const SphereBatchChecker::Primitive* primitives;
  int num_primitives;
  const SphereBatchChecker::Reach* reach;  // per group, num_primitives entries
  bool use_reach;                          // every lane's slides within the travel reach assumes
  const SphereBatchChecker::SelfPair* self_pairs;
  int num_self_pairs;
  const double *x, *s, *c;  // joint j, lane l at [4 j + l]
  double* T;                // per body: R (row-major, 9 vectors), p (3 vectors)
  double* G;                // per group: its bounding sphere's centre, world (3 vectors)
  double* P;                // per sphere: its centre, world (3 vectors)
  unsigned char* ready;     // per group: P filled
};

// The kernels, twice: portable (SSE2 on x86-64), and on x86-64 with GCC also for AVX2 (four
// lanes in one register), picked once by the CPU the program runs on. Each copy lives in its own
// namespace and calls only its own functions, so the two never mix. No FMA in either: both do
// the same IEEE operations in the same order and give the same bits (as models/sincos.cpp).
// The kernels' lambdas are inlined where they are used (compiled for that copy's instructions).
#define NULLSPACE_INLINE __attribute__((always_inline))
namespace {
namespace kernel_portable {
#define NULLSPACE_KERNEL_AVX2 0
#include "sphere_batch_kernel.inc"
#undef NULLSPACE_KERNEL_AVX2
}  // namespace kernel_portable
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define NULLSPACE_HAVE_AVX2_KERNEL 1
#pragma GCC push_options
#pragma GCC target("avx2")
namespace kernel_avx2 {
#define NULLSPACE_KERNEL_AVX2 1
#include "sphere_batch_kernel.inc"
#undef NULLSPACE_KERNEL_AVX2
}  // namespace kernel_avx2
#pragma GCC pop_options
#else
#define NULLSPACE_HAVE_AVX2_KERNEL 0
#endif
}  // namespace

namespace {

void copy_rows(const Eigen::Matrix3d& R, double* out) {
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) out[3 * r + c] = R(r, c);
  }
}

}  // namespace

std::unique_ptr<SphereBatchChecker> SphereBatchChecker::make(const CollisionChecker& checker,
                                                             std::string* why) {
  auto refuse = [&](const std::string& reason) {
    if (why) *why = reason;
    return std::unique_ptr<SphereBatchChecker>();
  };
  const RobotModel& model = checker.model();
  const CollisionSpace& space = checker.space();
  if (space.field() != nullptr) return refuse("the collision space has voxel obstacles (a distance field)");
  std::unique_ptr<SphereBatchChecker> b(new SphereBatchChecker());
  b->dof_ = model.dof();
  b->classify_group_ = kernel_portable::classify_group;
  b->clearance_group_ = kernel_portable::clearance_group;
#if NULLSPACE_HAVE_AVX2_KERNEL
  if (__builtin_cpu_supports("avx2")) {
    b->classify_group_ = kernel_avx2::classify_group;
    b->clearance_group_ = kernel_avx2::clearance_group;
  }
#endif
  b->bodies_ = model.num_bodies();

  // Spheres grouped by body, each group with a bounding sphere.
  std::vector<std::vector<Sphere>> per_body(static_cast<std::size_t>(b->bodies_));
  for (const CollisionShape& s : model.collision_shapes()) {
    if (s.type != CollisionShape::Type::Sphere || !(s.radius > 0.0)) {
      return refuse("the robot's collision geometry is not all spheres");
    }
    Sphere sp;
    for (int k = 0; k < 3; ++k) sp.c[k] = s.X_BS.p[k];
    sp.r = s.radius;
    per_body[s.body].push_back(sp);
  }
  std::vector<int> group_of(static_cast<std::size_t>(b->bodies_), -1);
  for (int body = 0; body < b->bodies_; ++body) {
    const std::vector<Sphere>& list = per_body[body];
    if (list.empty()) continue;
    BodySpheres g;
    g.body = body;
    g.first = static_cast<int>(b->spheres_.size());
    g.count = static_cast<int>(list.size());
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo;
    for (const Sphere& s : list) {
      const Eigen::Vector3d c(s.c[0], s.c[1], s.c[2]);
      lo = lo.cwiseMin(c);
      hi = hi.cwiseMax(c);
    }
    const Eigen::Vector3d centre = 0.5 * (lo + hi);
    for (const Sphere& s : list) {
      g.r = std::max(g.r, (Eigen::Vector3d(s.c[0], s.c[1], s.c[2]) - centre).norm() + s.r);
    }
    // A little more than the largest distance: rounding must never let a sphere poke out.
    g.r *= 1.0 + 1e-12;
    for (int k = 0; k < 3; ++k) g.c[k] = centre[k];
    group_of[body] = static_cast<int>(b->groups_.size());
    b->groups_.push_back(g);
    b->spheres_.insert(b->spheres_.end(), list.begin(), list.end());
  }

  // The kinematic chain: R_PB(q) = X_PJ.R · Rot(axis, q) = A + cos q · C + sin q · S.
  const Transform& X_WR = model.root_pose();
  copy_rows(X_WR.R, b->root_);
  for (int k = 0; k < 3; ++k) b->root_[9 + k] = X_WR.p[k];
  for (int i = 1; i < b->bodies_; ++i) {
    const Body& body = model.bodies()[i];
    BodyStep st;
    st.parent = body.parent;
    st.q = i - 1;
    const Eigen::Vector3d& a = body.axis;
    const Eigen::Matrix3d& R = body.X_PJ.R;
    for (int k = 0; k < 3; ++k) st.p[k] = body.X_PJ.p[k];
    // A joint frame turned by quarter turns only (the model snaps those: RobotModel's R_perm)
    // is a signed permutation of its parent's columns.
    const bool permutation = body.R_perm[0] >= 0 && body.R_residuals == 0;
    if (permutation) {
      for (int k = 0; k < 3; ++k) {
        st.perm[k] = body.R_perm[k];
        st.sign[k] = body.R_sign[k];
      }
    } else {
      copy_rows(R, st.A);
    }
    if (model.joints()[i - 1].type == JointType::Prismatic) {
      st.kind = BodyStep::kPrismatic;
      const Eigen::Vector3d dir = R * a;  // the slide, parent frame
      for (int k = 0; k < 3; ++k) st.S[k] = dir[k];
    } else if (body.axis_index >= 0) {
      st.kind = BodyStep::kPrincipal;
      st.axis = body.axis_index;
      st.axis_sign = body.axis_sign;
    } else {
      st.kind = BodyStep::kGeneral;
      st.perm[0] = -1;
      const Eigen::Matrix3d aa = a * a.transpose();
      Eigen::Matrix3d ax;
      ax << 0.0, -a.z(), a.y(), a.z(), 0.0, -a.x(), -a.y(), a.x(), 0.0;
      copy_rows(R * aa, st.A);
      copy_rows(R * (Eigen::Matrix3d::Identity() - aa), st.C);
      copy_rows(R * ax, st.S);
    }
    b->steps_.push_back(st);
  }

  for (const PrimitiveObstacle& po : space.primitives()) {
    const ConvexShape& s = po.shape;
    Primitive p;
    switch (s.type) {
      case ConvexShape::Type::Sphere:
        p.type = 0;
        p.radius = s.radius;
        break;
      case ConvexShape::Type::Box:
        p.type = 1;
        for (int k = 0; k < 3; ++k) p.h[k] = s.half_extents[k];
        break;
      case ConvexShape::Type::Cylinder:
        p.type = 2;
        p.h[0] = s.radius;
        p.h[2] = s.half_length;
        break;
      case ConvexShape::Type::Capsule:
        p.type = 3;
        p.h[0] = s.radius;
        p.h[2] = s.half_length;
        p.radius = s.radius;
        break;
      default:
        return refuse("a known obstacle is not a box, sphere, cylinder or capsule");
    }
    copy_rows(s.X_WS.R.transpose(), p.R);
    p.bound = s.bounding_radius() * (1.0 + 1e-12);
    for (int k = 0; k < 3; ++k) p.p[k] = s.X_WS.p[k];
    b->primitives_.push_back(p);
  }

  // The slides the reach bounds below assume; a configuration beyond them skips that culling.
  b->travel_.assign(static_cast<std::size_t>(b->dof_), std::numeric_limits<double>::infinity());
  for (int j = 0; j < b->dof_; ++j) {
    const Joint& joint = model.joints()[j];
    if (joint.type == JointType::Prismatic)
      b->travel_[j] = std::max(std::abs(joint.lower), std::abs(joint.upper));
  }
  // Where each body can be: its bounding ball's centre stays within `reach` of a fixed point
  // (the origin of the first joint below the root on its chain, which the joints below it
  // only turn about or slide from), so primitives farther than that never need a test.
  {
    const int nb = b->bodies_;
    std::vector<Eigen::Vector3d> anchor(static_cast<std::size_t>(nb), X_WR.p);
    std::vector<double> reach(static_cast<std::size_t>(nb), 0.0);
    for (int i = 1; i < nb; ++i) {
      const Body& body = model.bodies()[i];
      const Joint& joint = model.joints()[i - 1];
      const double travel =
          joint.type == JointType::Prismatic ? std::max(std::abs(joint.lower), std::abs(joint.upper)) : 0.0;
      if (body.parent == 0) {
        anchor[i] = X_WR * body.X_PJ.p;
        reach[i] = travel;
      } else {
        anchor[i] = anchor[body.parent];
        reach[i] = reach[body.parent] + body.X_PJ.p.norm() + travel;
      }
    }
    for (BodySpheres& g : b->groups_) {
      g.reach_first = static_cast<int>(b->reach_.size());
      const Eigen::Vector3d c(g.c[0], g.c[1], g.c[2]);
      // The root's spheres do not move: their centre is the anchor.
      const Eigen::Vector3d at = g.body == 0 ? Eigen::Vector3d(X_WR * c) : anchor[g.body];
      const double far = g.body == 0 ? g.r : reach[g.body] + c.norm() + g.r;
      for (int o = 0; o < static_cast<int>(space.primitives().size()); ++o) {
        double lower = point_shape_distance(space.primitives()[o].shape, at) - far;
        if (!std::isfinite(lower)) lower = -std::numeric_limits<double>::infinity();
        // A little less than the bound: rounding must never skip a primitive in reach.
        b->reach_.push_back({o, lower - 1e-9 * (1.0 + std::abs(lower))});
      }
      std::sort(b->reach_.begin() + g.reach_first, b->reach_.end(), [](const Reach& x, const Reach& y) {
        return x.lower < y.lower || (x.lower == y.lower && x.primitive < y.primitive);
      });
    }
  }

  for (const auto& [ba, bb] : checker.self_pairs()) {
    if (group_of[ba] < 0 || group_of[bb] < 0) continue;
    b->self_pairs_.push_back({group_of[ba], group_of[bb]});
  }

  const std::size_t lanes = kLanes;
  b->x_.assign(lanes * static_cast<std::size_t>(b->dof_), 0.0);
  b->s_.assign(b->x_.size(), 0.0);
  b->c_.assign(b->x_.size(), 0.0);
  b->work_.assign(
      lanes * (12 * static_cast<std::size_t>(b->bodies_) + 3 * b->groups_.size() + 3 * b->spheres_.size()) +
          b->groups_.size(),
      0.0);
  return b;
}

SphereBatchChecker::Kernel SphereBatchChecker::kernel() {
  double* T = work_.data();
  double* G = T + kLanes * 12 * static_cast<std::size_t>(bodies_);
  double* P = G + kLanes * 3 * groups_.size();
  auto* ready = reinterpret_cast<unsigned char*>(P + kLanes * 3 * spheres_.size());
  return Kernel{steps_.data(),
                bodies_,
                root_,
                spheres_.data(),
                groups_.data(),
                static_cast<int>(groups_.size()),
                primitives_.data(),
                static_cast<int>(primitives_.size()),
                reach_.data(),
                true,
                self_pairs_.data(),
                static_cast<int>(self_pairs_.size()),
                x_.data(),
                s_.data(),
                c_.data(),
                T,
                G,
                P,
                ready};
}

bool SphereBatchChecker::load_lanes(const double* Q, int n, int first) {
  // Lane l takes configuration first + l; past the end, the last one again.
  bool within = true;
  for (int l = 0; l < kLanes; ++l) {
    const double* q = Q + static_cast<std::ptrdiff_t>(std::min(first + l, n - 1)) * dof_;
    for (int j = 0; j < dof_; ++j) {
      x_[static_cast<std::size_t>(kLanes * j + l)] = q[j];
      within = within && !(std::abs(q[j]) > travel_[static_cast<std::size_t>(j)]);
    }
  }
  detail::sincos_batch(x_.data(), s_.data(), c_.data(), kLanes * dof_);
  return within;
}

SphereBatchChecker::Verdict SphereBatchChecker::classify(const double* Q, int n, double lo, double hi,
                                                         unsigned char* each) {
  Kernel k = kernel();
  bool near = false;
  for (int first = 0; first < n; first += kLanes) {
    k.use_reach = load_lanes(Q, n, first);
    const int bits = classify_group_(k, lo, hi);
    const int lanes = std::min(kLanes, n - first);
    const int mask = (1 << lanes) - 1;
    if ((bits >> kLanes) & mask) {
      // Stopped: the lanes of this group not found below lo were not all tested, and the
      // configurations after it not at all: none is known to be clear.
      if (each) std::fill(each + first, each + n, static_cast<unsigned char>(2));
      return Verdict::Below;
    }
    if (each) {
      for (int l = 0; l < lanes; ++l) each[first + l] = (bits >> l & 1) ? 1 : 0;
    }
    near = near || (bits & mask);
  }
  return near ? Verdict::Near : Verdict::Clear;
}

bool SphereBatchChecker::clearances(const double* Q, int n, const double* caps, double stop, double* out) {
  Kernel k = kernel();
  for (int first = 0; first < n; first += kLanes) {
    k.use_reach = load_lanes(Q, n, first);
    const int lanes = std::min(kLanes, n - first);
    double best[kLanes];
    for (int l = 0; l < kLanes; ++l) best[l] = caps[first + std::min(l, lanes - 1)];
    const int stopped = clearance_group_(k, best, stop);
    std::copy_n(best, lanes, out + first);
    if (stopped) {
      for (int l = 0; l < lanes; ++l) {
        if (best[l] < stop) return false;
      }
    }
  }
  return true;
}

}  // namespace nullspace
