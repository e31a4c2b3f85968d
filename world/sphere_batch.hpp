// Clearance thresholds for many configurations at once, in SIMD lanes: the vectorized
// validity path of the planner (VAMP's idea: Thomason, Kingston, Kavraki, "Motions in
// Microseconds via Vectorized Sampling-Based Planning", ICRA 2024), for robots whose collision
// geometry is spheres (spherized models such as the MotionBenchMaker Panda) against the known
// primitives of a collision space (boxes, spheres, cylinders, capsules).
//
// Four configurations go through forward kinematics together (each transform entry a vector of
// four doubles: AVX2 on x86-64 CPUs that have it, chosen when the checker is made, two SSE2
// halves otherwise), then every sphere is tested against every primitive and every checked self pair
// with squared distances (no square root except a cylinder's radial distance), a body's
// bounding sphere first: a body whose bound is clear of an obstacle on all four lanes skips
// its spheres. The answer is a verdict on thresholds, not a distance: whether every
// configuration's clearance is at least `hi`, some lies in [lo, hi), or some is below `lo`
// (then evaluation stops). The clearance meant is CollisionChecker::clearance's: the smallest
// signed distance over the robot's spheres against the primitives and over the checker's self
// pairs; the verdicts equal the scalar checker's (tests/world/sphere_batch_test.cpp) but for
// rounding (the two forward kinematics differ by ~1e-15 m), within or beyond the joint limits.
//
// Nothing allocates after construction; one instance per thread (it holds its work arrays).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "nullspace/world/collision_checker.hpp"

namespace nullspace {

class SphereBatchChecker {
 public:
  static constexpr int kLanes = 4;
  enum class Verdict { Clear, Near, Below };

  /// The batch path of a checker, or null with the reason in *why (if given): it needs every
  /// collision shape of the robot to be a sphere of positive radius and a space without voxel
  /// obstacles (its distance field is the scalar checker's).
  static std::unique_ptr<SphereBatchChecker> make(const CollisionChecker& checker,
                                                  std::string* why = nullptr);

  int dof() const { return dof_; }

  /// Q: n ≥ 0 configurations one after another (dof values each). Below if some configuration
  /// has a clearance < lo (evaluation stops at the first group of four that has one), else Near
  /// if some has a clearance < hi, else Clear. Requires 0 ≤ lo ≤ hi. Joint limits are not
  /// looked at. With `each` (n entries), also each configuration's own verdict (0 Clear,
  /// 1 Near, 2 Below); after a stop, every entry from the stopping group on says Below (not
  /// known to be clear).
  Verdict classify(const double* Q, int n, double lo, double hi, unsigned char* each = nullptr);

  /// The clearance of each of the n configurations of Q, as CollisionChecker::clearance(q, cap)
  /// gives it (exact below caps[i]; caps[i] when nothing is nearer), into out. Returns false
  /// as soon as a group of four has one below stop (the outputs from that group on are then
  /// incomplete); true when every configuration has been measured.
  bool clearances(const double* Q, int n, const double* caps, double stop, double* out);

  /// Bodies, spheres, primitives and self pairs the batch checks (for tests and reports).
  int sphere_count() const { return static_cast<int>(spheres_.size()); }
  int primitive_count() const { return static_cast<int>(primitives_.size()); }
  int self_pair_count() const { return static_cast<int>(self_pairs_.size()); }

  // The batch's data, laid out for the kernel (public for the kernel in the .cpp file).
  struct BodyStep {
    enum Kind { kPrincipal, kGeneral, kPrismatic };
    int parent = -1, q = -1;
    Kind kind = kPrincipal;
    // The joint frame's rotation R_PJ: a signed permutation (column c is sign[c] · e_perm[c];
    // perm[0] = −1 otherwise) or A (row-major). kPrincipal: a turn by axis_sign · q about axis
    // K of the joint frame. kGeneral: R_PB = A + cos q · C + sin q · S (Rodrigues, A, C, S
    // with R_PJ folded in). kPrismatic: a slide by q along S[0..2] (R_PJ times the axis: parent frame).
    int perm[3] = {-1, -1, -1};
    double sign[3] = {1.0, 1.0, 1.0};
    int axis = 2;
    double axis_sign = 1.0;
    double A[9] = {}, C[9] = {}, S[9] = {}, p[3] = {};
  };
  struct Sphere {
    double c[3] = {};  // centre, body frame
    double r = 0.0;
  };
  struct BodySpheres {
    int body = 0, first = 0, count = 0;  // spheres_[first, first + count)
    double c[3] = {};                    // bounding sphere of them, body frame
    double r = 0.0;
    int reach_first = 0;  // its primitives in reach_, nearest first
  };
  /// A primitive and a lower bound on its distance to a body's bounding sphere over every
  /// configuration (the body's chain cannot reach farther from the fixed joint it hangs from).
  struct Reach {
    int primitive = 0;
    double lower = 0.0;
  };
  struct Primitive {
    int type = 0;         // 0 sphere, 1 box, 2 cylinder, 3 capsule
    double R[9] = {};     // world to shape frame (row-major)
    double p[3] = {};     // shape origin, world
    double h[3] = {};     // box half extents; cylinder and capsule: h[0] radius, h[2] half length
    double radius = 0.0;  // sphere, capsule: added to the distance
    double bound = 0.0;   // radius of a ball about p that contains the primitive
  };
  struct SelfPair {
    int a = 0, b = 0;  // indices into groups_
  };
  struct Kernel;  // the kernel's view of the data and the work arrays (the .cpp file)

 private:
  SphereBatchChecker() = default;
  Kernel kernel();
  // The joint angles of configurations first.. of Q into the lanes, with their sines and cosines;
  // false when a prismatic joint of one is beyond the travel the reach bounds assume.
  bool load_lanes(const double* Q, int n, int first);

  int dof_ = 0;
  int bodies_ = 0;
  // The kernels of this CPU (AVX2 where GCC on x86-64 built them and the CPU has it, else portable).
  int (*classify_group_)(const Kernel&, double, double) = nullptr;
  int (*clearance_group_)(const Kernel&, double*, double) = nullptr;
  double root_[12] = {};             // root pose: R row-major, then p
  std::vector<BodyStep> steps_;      // one per body after the root
  std::vector<Sphere> spheres_;      // grouped by body
  std::vector<BodySpheres> groups_;  // bodies with spheres
  std::vector<Primitive> primitives_;
  std::vector<SelfPair> self_pairs_;
  std::vector<Reach> reach_;    // per group, every primitive, by increasing lower bound
  std::vector<double> travel_;  // per joint: the |q| the reach bounds assume (prismatic: the limits)
  // Work arrays: joint angles of a group lane by lane, their sines and cosines, and the
  // kernel's transforms and sphere centres (vectors of four doubles, stored as doubles).
  std::vector<double> x_, s_, c_;
  std::vector<double> work_;
};

}  // namespace nullspace
