#include "nullspace/world/collision_checker.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "nullspace/models/kinematics.hpp"

namespace nullspace {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kLimitSlack = 1e-9;  // rad or m, as in scene validation
constexpr double kContactAtReference =
    1e-6;                        // m: self pairs this close at the reference configuration are skipped
constexpr double kTouch = 1e-9;  // m: floating-point noise; a distance above margin − kTouch counts as margin
// m: a pair is culled only when its cheap bound clears the running best by this much, far more
// than the rounding of either computation, so culling never changes a result.
constexpr double kCullSlack = 1e-7;

ConvexShape place(const Transform& X_WB, const ConvexShape& local) {
  ConvexShape s = local;
  if (s.type == ConvexShape::Type::Sphere) {
    s.X_WS.p = X_WB * local.X_WS.p;
  } else {
    s.X_WS = X_WB * local.X_WS;
  }
  return s;
}

}  // namespace

CollisionCheckerOptions CollisionCheckerOptions::from(const CollisionSettings& settings) {
  CollisionCheckerOptions o;
  o.margin = settings.margin;
  o.self_collision = settings.self_collision;
  o.ignore = settings.ignore;
  return o;
}

CollisionChecker CollisionChecker::for_scene(const Scene& scene, const CollisionSpace& space) {
  return CollisionChecker(scene.model, space, CollisionCheckerOptions::from(scene.collision));
}

CollisionChecker::CollisionChecker(const RobotModel& model, const CollisionSpace& space,
                                   const CollisionCheckerOptions& options)
    : model_(&model), space_(&space), options_(options), data_(model) {
  const double res = space.field() ? space.field()->resolution() : space.world().resolution;
  // The field's bound is at most 2·√3·r below the voxel distance: search exactly that far.
  refine_reach_ = 2.0 * std::sqrt(3.0) * res + 1e-3;
  const auto& shapes = model.collision_shapes();
  bodies_.assign(model.num_bodies(), BodyBound{});
  std::vector<int> order(shapes.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return shapes[a].body < shapes[b].body; });
  for (int s : order) {
    const CollisionShape& cs = shapes[s];
    Element e;
    e.shape = s;
    e.body = cs.body;
    e.first_sample = static_cast<int>(samples_B_.size());
    switch (cs.type) {
      case CollisionShape::Type::Sphere:
        e.local = ConvexShape::sphere(cs.X_BS.p, cs.radius);
        e.bound = cs.radius;
        samples_B_.push_back(cs.X_BS.p);
        e.sample_radius = cs.radius;
        break;
      case CollisionShape::Type::Capsule: {
        const double hl = 0.5 * cs.length;
        e.local = ConvexShape::capsule(cs.X_BS, cs.radius, hl);
        e.bound = cs.radius + hl;
        // Spacing δ with √(r² + δ²/4) − r ≤ ε = r_voxel/4: each sample's ball bulges at most ε.
        const double eps = 0.25 * res;
        const double spacing = 2.0 * std::sqrt(2.0 * cs.radius * eps + eps * eps);
        const int segments =
            cs.length > 0.0 ? std::max(1, static_cast<int>(std::ceil(cs.length / spacing))) : 0;
        for (int k = 0; k <= segments; ++k) {
          const double z = segments > 0 ? -hl + cs.length * k / segments : 0.0;
          samples_B_.push_back(cs.X_BS * Eigen::Vector3d(0.0, 0.0, z));
        }
        const double half_gap = segments > 0 ? 0.5 * cs.length / segments : 0.0;
        e.sample_radius = std::sqrt(cs.radius * cs.radius + half_gap * half_gap);
        break;
      }
      case CollisionShape::Type::Box: {
        e.local = ConvexShape::box(cs.X_BS, cs.half_extents);
        e.bound = cs.half_extents.norm();
        // Sub-boxes of edge at most 2 voxels; each sample is a sub-box centre.
        Eigen::Vector3i n;
        Eigen::Vector3d sub;
        for (int k = 0; k < 3; ++k) {
          n[k] = std::max(1, static_cast<int>(std::ceil(2.0 * cs.half_extents[k] / (2.0 * res))));
          sub[k] = 2.0 * cs.half_extents[k] / n[k];
        }
        for (int i = 0; i < n.x(); ++i)
          for (int j = 0; j < n.y(); ++j)
            for (int k = 0; k < n.z(); ++k) {
              const Eigen::Vector3d c =
                  -cs.half_extents + sub.cwiseProduct(Eigen::Vector3d(i + 0.5, j + 0.5, k + 0.5));
              samples_B_.push_back(cs.X_BS * c);
            }
        e.sample_radius = 0.5 * sub.norm();
        break;
      }
      case CollisionShape::Type::Hull: {
        e.local = ConvexShape::convex_hull(cs.X_BS, cs.hull.get());
        e.bound = cs.hull->radius;
        // The hull's sphere cover: each sample a sphere centre with its own radius.
        for (const Eigen::Vector4d& ball : cs.hull->spheres) {
          samples_B_.push_back(cs.X_BS * Eigen::Vector3d(ball.head<3>()));
          sample_radii_.push_back(ball[3]);
        }
        e.sample_radius = -1.0;  // per sample
        break;
      }
    }
    sample_radii_.resize(samples_B_.size(), e.sample_radius);
    e.num_samples = static_cast<int>(samples_B_.size()) - e.first_sample;
    const int index = static_cast<int>(elements_.size());
    BodyBound& b = bodies_[cs.body];
    if (b.count == 0) b.first = index;
    ++b.count;
    elements_.push_back(e);
  }
  // Body bounds: the box around the elements' bounding balls, then a ball about its centre.
  for (BodyBound& b : bodies_) {
    if (b.count == 0) continue;
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(kInf), hi = Eigen::Vector3d::Constant(-kInf);
    for (int e = b.first; e < b.first + b.count; ++e) {
      const Eigen::Vector3d c = elements_[e].local.X_WS.p;
      lo = lo.cwiseMin(c - Eigen::Vector3d::Constant(elements_[e].bound));
      hi = hi.cwiseMax(c + Eigen::Vector3d::Constant(elements_[e].bound));
    }
    b.centre_B = 0.5 * (lo + hi);
    for (int e = b.first; e < b.first + b.count; ++e) {
      b.radius = std::max(b.radius, (elements_[e].local.X_WS.p - b.centre_B).norm() + elements_[e].bound);
    }
  }
  world_.resize(elements_.size());
  world_stamp_.assign(elements_.size(), 0);
  centres_W_.assign(elements_.size(), Eigen::Vector3d::Zero());
  for (const Element& e : elements_) {
    centres_B_.push_back(e.local.X_WS.p);
    bounds_.push_back(e.bound);
  }
  centres_stamp_.assign(bodies_.size(), 0);
  for (const PrimitiveObstacle& p : space.primitives()) {
    PrimitiveCull c;
    c.type = p.shape.type;
    c.R_SW = p.shape.X_WS.R.transpose();
    c.p_W = p.shape.X_WS.p;
    c.half_extents = p.shape.half_extents;
    c.radius = p.shape.radius;
    c.half_length = p.shape.half_length;
    cull_.push_back(c);
  }

  // Self pairs: not parent–child, not ignored, not in contact at the reference configuration.
  if (options_.self_collision) {
    std::vector<std::pair<int, int>> ignored;
    for (const auto& [la, lb] : options_.ignore) {
      const int fa = model.frame_index(la), fb = model.frame_index(lb);
      if (fa < 0 || fb < 0) continue;
      const int a = model.frames()[fa].body, b = model.frames()[fb].body;
      ignored.emplace_back(std::min(a, b), std::max(a, b));
    }
    forward(reference_configuration(model));
    for (int a = 0; a < model.num_bodies(); ++a) {
      if (bodies_[a].count == 0) continue;
      for (int b = a + 1; b < model.num_bodies(); ++b) {
        if (bodies_[b].count == 0) continue;
        if (model.bodies()[b].parent == a || model.bodies()[a].parent == b) continue;
        if (std::find(ignored.begin(), ignored.end(), std::make_pair(a, b)) != ignored.end()) continue;
        if (body_distance(a, b) > kContactAtReference) self_pairs_.emplace_back(a, b);
      }
    }
  }
  // The root body never moves: its distance to the (static) world is computed once, against
  // what world_lists says it is measured against.
  forward(reference_configuration(model));
  if (bodies_[0].count > 0) {
    Pair best;
    const WorldLists root = world_lists(0);
    for (int e = bodies_[0].first; e < bodies_[0].first + bodies_[0].count; ++e) {
      for (int l = 0; l < root.count; ++l) {
        for (const PrimitiveObstacle& p : *root.lists[l]) {
          const double d = shape_distance(world_shape(e), p.shape).distance;
          if (d < best.d) best = Pair{d, e, -1, p.obstacle};
        }
      }
      if (root.field) {
        VoxelHit hit;
        element_voxels(e, kInf, false, hit);
        if (hit.d < best.d) best = Pair{hit.d, e, -1, hit.obstacle};
      }
    }
    root_world_ = best;
    root_cached_ = true;
  }
}

CollisionChecker::WorldLists CollisionChecker::world_lists(int body) const {
  if (body == 0 && !space_->rasterized_primitives().empty()) {
    return WorldLists{{&space_->primitives(), &space_->rasterized_primitives()}, 2, false};
  }
  return WorldLists{{&space_->primitives(), nullptr}, 1, space_->field() != nullptr};
}

CollisionChecker::CollisionChecker(const CollisionChecker& other)
    : model_(other.model_),
      space_(other.space_),
      options_(other.options_),
      data_(other.data_),
      state_(other.state_ == &other.data_ ? &data_ : other.state_),
      elements_(other.elements_),
      samples_B_(other.samples_B_),
      sample_radii_(other.sample_radii_),
      bodies_(other.bodies_),
      self_pairs_(other.self_pairs_),
      world_(other.world_),
      world_stamp_(other.world_stamp_),
      cull_(other.cull_),
      centres_B_(other.centres_B_),
      bounds_(other.bounds_),
      centres_W_(other.centres_W_),
      centres_stamp_(other.centres_stamp_),
      stamp_(other.stamp_),
      refine_reach_(other.refine_reach_),
      root_world_(other.root_world_),
      root_cached_(other.root_cached_) {}

CollisionChecker& CollisionChecker::operator=(const CollisionChecker& other) {
  if (this != &other) {
    CollisionChecker copy(other);
    *this = std::move(copy);
  }
  return *this;
}

CollisionChecker::CollisionChecker(CollisionChecker&& other) noexcept
    : model_(other.model_),
      space_(other.space_),
      options_(std::move(other.options_)),
      data_(std::move(other.data_)),
      state_(other.state_ == &other.data_ ? &data_ : other.state_),
      elements_(std::move(other.elements_)),
      samples_B_(std::move(other.samples_B_)),
      sample_radii_(std::move(other.sample_radii_)),
      bodies_(std::move(other.bodies_)),
      self_pairs_(std::move(other.self_pairs_)),
      world_(std::move(other.world_)),
      world_stamp_(std::move(other.world_stamp_)),
      cull_(std::move(other.cull_)),
      centres_B_(std::move(other.centres_B_)),
      bounds_(std::move(other.bounds_)),
      centres_W_(std::move(other.centres_W_)),
      centres_stamp_(std::move(other.centres_stamp_)),
      stamp_(other.stamp_),
      refine_reach_(other.refine_reach_),
      root_world_(other.root_world_),
      root_cached_(other.root_cached_) {}

CollisionChecker& CollisionChecker::operator=(CollisionChecker&& other) noexcept {
  if (this != &other) {
    const bool own = other.state_ == &other.data_;
    model_ = other.model_;
    space_ = other.space_;
    options_ = std::move(other.options_);
    data_ = std::move(other.data_);
    state_ = own ? &data_ : other.state_;
    elements_ = std::move(other.elements_);
    samples_B_ = std::move(other.samples_B_);
    sample_radii_ = std::move(other.sample_radii_);
    bodies_ = std::move(other.bodies_);
    self_pairs_ = std::move(other.self_pairs_);
    world_ = std::move(other.world_);
    world_stamp_ = std::move(other.world_stamp_);
    cull_ = std::move(other.cull_);
    centres_B_ = std::move(other.centres_B_);
    bounds_ = std::move(other.bounds_);
    centres_W_ = std::move(other.centres_W_);
    centres_stamp_ = std::move(other.centres_stamp_);
    stamp_ = other.stamp_;
    refine_reach_ = other.refine_reach_;
    root_world_ = other.root_world_;
    root_cached_ = other.root_cached_;
  }
  return *this;
}

void CollisionChecker::forward(const Eigen::Ref<const Eigen::VectorXd>& q) {
  forward_kinematics(*model_, data_, q);
  state_ = &data_;
  update_bodies();
}

Eigen::VectorXd reference_configuration(const RobotModel& model) {
  Eigen::VectorXd q = Eigen::VectorXd::Zero(model.dof());
  for (int i = 0; i < model.dof(); ++i) {
    const Joint& j = model.joints()[i];
    if (j.lower > 0.0 || j.upper < 0.0) q[i] = 0.5 * (j.lower + j.upper);
  }
  return q;
}

void CollisionChecker::set_configuration(const Eigen::Ref<const Eigen::VectorXd>& q) {
  forward(q);
}

double CollisionChecker::body_distance(int a, int b, double cap) {
  const BodyBound& A = bodies_[a];
  const BodyBound& B = bodies_[b];
  if (A.count == 0 || B.count == 0) return kInf;
  if ((A.centre_W - B.centre_W).norm() - A.radius - B.radius >= cap) return cap;
  double best = cap;
  for (int i = A.first; i < A.first + A.count; ++i) {
    const ConvexShape& si = world_shape(i);
    for (int j = B.first; j < B.first + B.count; ++j) {
      const ConvexShape& sj = world_shape(j);
      const double lb = (si.X_WS.p - sj.X_WS.p).norm() - elements_[i].bound - elements_[j].bound;
      if (lb >= best) continue;
      const bool spheres = si.type == ConvexShape::Type::Sphere && sj.type == ConvexShape::Type::Sphere;
      best = std::min(best, spheres ? lb : shape_distance(si, sj).distance);
    }
  }
  return best;
}

void CollisionChecker::set_state(const RobotData& data) {
  state_ = &data;
  update_bodies();
}

void CollisionChecker::update_bodies() {
  ++stamp_;
  for (int b = 0; b < static_cast<int>(bodies_.size()); ++b) {
    if (bodies_[b].count > 0) bodies_[b].centre_W = state_->X_WB[b] * bodies_[b].centre_B;
  }
}

const ConvexShape& CollisionChecker::world_shape(int e) {
  if (world_stamp_[e] != stamp_) {
    world_[e] = place(state_->X_WB[elements_[e].body], elements_[e].local);
    world_stamp_[e] = stamp_;
  }
  return world_[e];
}

const Eigen::Vector3d* CollisionChecker::body_centres(int b) {
  const BodyBound& bb = bodies_[b];
  if (centres_stamp_[b] != stamp_) {
    const Transform& X = state_->X_WB[b];
    for (int e = bb.first; e < bb.first + bb.count; ++e) centres_W_[e] = X * centres_B_[e];
    centres_stamp_[b] = stamp_;
  }
  return centres_W_.data() + bb.first;
}

int CollisionChecker::violated_joint(const Eigen::Ref<const Eigen::VectorXd>& q) const {
  // The model's contiguous copies of the joints' limits (a few cache lines, not the joints).
  const Eigen::VectorXd& lower = model_->lower_limits();
  const Eigen::VectorXd& upper = model_->upper_limits();
  for (int i = 0; i < model_->dof(); ++i) {
    if (!(q[i] >= lower[i] - kLimitSlack && q[i] <= upper[i] + kLimitSlack)) return i;
  }
  return -1;
}

void CollisionChecker::element_voxels(int e, double threshold, bool want_points, VoxelHit& hit) {
  const DistanceField& field = *space_->field();
  const Element& el = elements_[e];
  const Transform& X = state_->X_WB[el.body];
  hit = VoxelHit{};
  // Stage 1: the field at the element's samples (one read each, eight where inconclusive).
  int best_sample = -1;
  for (int k = el.first_sample; k < el.first_sample + el.num_samples; ++k) {
    const Eigen::Vector3d p = X * samples_B_[k];
    const double r = sample_radii_[k];
    double d = field.lower_bound(p) - r;
    if (d < threshold) d = std::max(d, field.refined_lower_bound(p) - r);
    if (d < hit.d) {
      hit.d = d;
      best_sample = k;
    }
  }
  const double limit = std::min(threshold, refine_reach_);
  if (options_.exact_voxels && hit.d < limit) {
    // Stage 2: exact distance to the voxel cubes near the element; where none is within
    // `limit`, the distance is at least `limit`.
    int obstacle = -1;
    Eigen::Vector3d pr, pv;
    double exact = limit;
    if (el.local.type != ConvexShape::Type::Box && el.local.type != ConvexShape::Type::Hull) {
      exact = field.voxel_distance(world_shape(e), limit, obstacle, &pr, &pv);
    } else {
      // A box or a hull: each sample's covering ball, exactly against the cubes.
      for (int k = el.first_sample; k < el.first_sample + el.num_samples; ++k) {
        const ConvexShape ball = ConvexShape::sphere(X * samples_B_[k], sample_radii_[k]);
        Eigen::Vector3d bpr, bpv;
        int o = -1;
        const double d = field.voxel_distance(ball, exact, o, &bpr, &bpv);
        if (o >= 0 && d < exact) {
          exact = d;
          obstacle = o;
          pr = bpr;
          pv = bpv;
        }
      }
    }
    if (obstacle >= 0) {
      hit.d = exact;
      hit.obstacle = obstacle;
      hit.p_robot = pr;
      hit.p_voxel = pv;
      hit.points = true;
      return;
    }
    hit.d = limit;
  }
  if (best_sample >= 0 && (want_points || hit.d < threshold)) {
    const Eigen::Vector3d x = X * samples_B_[best_sample];
    Eigen::Vector3d voxel;
    int owner = -1;
    if (field.closest_voxel(x, voxel, owner)) {
      hit.obstacle = owner;
      const Eigen::Vector3d v = x - voxel;
      const Eigen::Vector3d n = v.norm() > 1e-12 ? Eigen::Vector3d(v.normalized()) : Eigen::Vector3d::UnitZ();
      hit.p_robot = x - sample_radii_[best_sample] * n;
      hit.p_voxel = hit.p_robot - hit.d * n;
      hit.points = true;
    }
  }
}

inline bool CollisionChecker::beyond(const PrimitiveCull& c, const Eigen::Vector3d& x, double t) {
  using T = ConvexShape::Type;
  if (c.type == T::Sphere) {
    const double s = c.radius + t;  // distance >= t  <=>  |x − p| >= r + t
    return s <= 0.0 || (x - c.p_W).squaredNorm() >= s * s;
  }
  const Eigen::Vector3d v = c.R_SW * (x - c.p_W);
  switch (c.type) {
    case T::Box: {
      // The distance is at least the largest of |v_k| − h_k (exactly that inside), and outside
      // it is the norm of their positive parts.
      const Eigen::Vector3d q = v.cwiseAbs() - c.half_extents;
      const double m = q.maxCoeff();
      if (m >= t) return true;
      if (m <= 0.0) return false;                     // inside (its distance m < t)
      return q.cwiseMax(0.0).squaredNorm() >= t * t;  // here t > m > 0
    }
    case T::Cylinder: {
      // At least max(|z| − h, ρ − r).
      if (std::abs(v.z()) - c.half_length >= t) return true;
      const double s = c.radius + t;
      return s <= 0.0 || v.x() * v.x() + v.y() * v.y() >= s * s;
    }
    case T::Capsule: {
      const double s = c.radius + t;
      const double z = v.z() - std::clamp(v.z(), -c.half_length, c.half_length);
      return s <= 0.0 || v.x() * v.x() + v.y() * v.y() + z * z >= s * s;
    }
    default:
      return false;
  }
}

bool CollisionChecker::hull_beyond(int e, const ConvexShape& obstacle, double t) const {
  // The cover contains the hull: its distance is a lower bound on the hull's separation. Not
  // used against a running best in contact (below the touch tolerance): overlap depths are
  // estimates, not ordered so. At a best of about 0 (validity) it decides the sign, which is exact.
  if (t < -1e-6) return false;
  const Element& el = elements_[e];
  const Transform& X = state_->X_WB[el.body];
  for (int k = el.first_sample; k < el.first_sample + el.num_samples; ++k) {
    if (point_shape_distance(obstacle, X * samples_B_[k]) - sample_radii_[k] < t + kCullSlack) return false;
  }
  return el.num_samples > 0;
}

void CollisionChecker::world_query(double cap, double stop, Pair& best) {
  best = Pair{};
  best.d = cap;
  // The root body's distance was computed once, at construction (it never moves).
  if (root_cached_ && root_world_.d < best.d) {
    best = root_world_;
    if (best.d < stop) return;
  }
  const int first_body = root_cached_ ? 1 : 0;
  const int nb = static_cast<int>(bodies_.size());
  const std::vector<PrimitiveObstacle>& primitives = space_->primitives();
  for (std::size_t k = 0; k < primitives.size(); ++k) {
    const PrimitiveObstacle& p = primitives[k];
    const PrimitiveCull& c = cull_[k];
    for (int b = first_body; b < nb; ++b) {
      const BodyBound& bb = bodies_[b];
      if (bb.count == 0) continue;
      // Culled only where the exact test below would skip too (by kCullSlack to spare).
      if (beyond(c, bb.centre_W, best.d + bb.radius + kCullSlack)) continue;
      if (point_shape_distance(p.shape, bb.centre_W) - bb.radius >= best.d) continue;
      const Eigen::Vector3d* centres = body_centres(b);
      for (int e = bb.first; e < bb.first + bb.count; ++e) {
        if (beyond(c, centres[e - bb.first], best.d + bounds_[e] + kCullSlack)) continue;
        const Element& el = elements_[e];
        const ConvexShape& s = world_shape(e);
        const double lb = point_shape_distance(p.shape, s.X_WS.p) - el.bound;
        if (lb >= best.d) continue;
        if (el.local.type == ConvexShape::Type::Hull && hull_beyond(e, p.shape, best.d)) continue;
        const double d =
            el.local.type == ConvexShape::Type::Sphere ? lb : shape_distance(s, p.shape).distance;
        if (d < best.d) {
          best = Pair{d, e, -1, p.obstacle};
          if (best.d < stop) return;
        }
      }
    }
  }
  if (const DistanceField* field = space_->field()) {
    for (int b = first_body; b < nb; ++b) {
      const BodyBound& bb = bodies_[b];
      if (bb.count == 0) continue;
      if (field->lower_bound(bb.centre_W) - bb.radius >= best.d) continue;
      for (int e = bb.first; e < bb.first + bb.count; ++e) {
        VoxelHit hit;
        element_voxels(e, best.d, false, hit);
        if (hit.d < best.d) {
          best = Pair{hit.d, e, -1, hit.obstacle};
          if (best.d < stop) return;
        }
      }
    }
  }
}

void CollisionChecker::self_query(double cap, double stop, Pair& best) {
  best = Pair{};
  best.d = cap;
  for (const auto& [a, b] : self_pairs_) {
    const BodyBound& A = bodies_[a];
    const BodyBound& B = bodies_[b];
    if ((A.centre_W - B.centre_W).norm() - A.radius - B.radius >= best.d) continue;
    for (int i = A.first; i < A.first + A.count; ++i) {
      const ConvexShape& si = world_shape(i);
      for (int j = B.first; j < B.first + B.count; ++j) {
        const ConvexShape& sj = world_shape(j);
        const double lb = (si.X_WS.p - sj.X_WS.p).norm() - elements_[i].bound - elements_[j].bound;
        if (lb >= best.d) continue;
        const bool spheres = si.type == ConvexShape::Type::Sphere && sj.type == ConvexShape::Type::Sphere;
        const double d = spheres ? lb : shape_distance(si, sj).distance;
        if (d < best.d) {
          best = Pair{d, i, j, -1};
          if (best.d < stop) return;
        }
      }
    }
  }
}

bool CollisionChecker::is_valid(const Eigen::Ref<const Eigen::VectorXd>& q) {
  if (options_.joint_limits && violated_joint(q) >= 0) return false;
  forward(q);
  const double limit = options_.margin - kTouch;
  Pair p;
  world_query(limit, limit, p);
  if (p.d < limit) return false;
  self_query(limit, limit, p);
  return !(p.d < limit);
}

double CollisionChecker::clearance(const Eigen::Ref<const Eigen::VectorXd>& q, double cap) {
  forward(q);
  Pair w, s;
  world_query(cap, -kInf, w);
  self_query(w.d, -kInf, s);
  return std::min(w.d, s.d);
}

double CollisionChecker::world_clearance(double cap) {
  Pair w;
  world_query(cap, -kInf, w);
  return w.d;
}

double CollisionChecker::self_clearance(double cap) {
  Pair s;
  self_query(cap, -kInf, s);
  return s.d;
}

void CollisionChecker::fill_check(const Pair& w, const Pair& s, StateCheck& out) const {
  out.world_clearance = w.d;
  out.self_clearance = s.d;
  out.clearance = std::min(w.d, s.d);
  const bool world_decides = w.d <= s.d;
  const Pair& p = world_decides ? w : s;
  if (p.a >= 0) {
    out.shape = elements_[p.a].shape;
    out.body = elements_[p.a].body;
  }
  if (world_decides) {
    out.obstacle = p.obstacle;
  } else if (p.b >= 0) {
    out.other_shape = elements_[p.b].shape;
    out.other_body = elements_[p.b].body;
  }
  if (out.status == Validity::Valid) {
    const double limit = options_.margin - kTouch;
    if (w.d < limit && w.d <= s.d) {
      out.status = Validity::WorldCollision;
    } else if (s.d < limit) {
      out.status = Validity::SelfCollision;
    } else if (w.d < limit) {
      out.status = Validity::WorldCollision;
    }
  }
}

StateCheck CollisionChecker::check(const Eigen::Ref<const Eigen::VectorXd>& q) {
  StateCheck out;
  if (options_.joint_limits) {
    out.joint = violated_joint(q);
    if (out.joint >= 0) out.status = Validity::OutsideJointLimits;
  }
  forward(q);
  Pair w, s;
  world_query(kInf, -kInf, w);
  self_query(kInf, -kInf, s);
  fill_check(w, s, out);
  return out;
}

void CollisionChecker::proximity(const RobotData& data, const ProximityOptions& options,
                                 std::vector<ProximityPair>& out) {
  set_state(data);
  proximity(options, out);
}

void CollisionChecker::proximity(const ProximityOptions& options, std::vector<ProximityPair>& out) {
  // Per body a pair per known primitive and one from the field; the root, besides, one per
  // rasterized primitive (world_lists).
  const std::size_t most = bodies_.size() * (space_->primitives().size() + 1) +
                           space_->rasterized_primitives().size() + self_pairs_.size();
  if (out.capacity() < most) out.reserve(most);
  out.clear();
  const double limit = options.max_distance;
  const int nb = static_cast<int>(bodies_.size());
  for (int b = 0; b < nb; ++b) {
    const BodyBound& bb = bodies_[b];
    if (bb.count == 0) continue;
    const std::size_t body_start = out.size();
    const WorldLists against = world_lists(b);
    for (int l = 0; l < against.count; ++l) {
      for (const PrimitiveObstacle& p : *against.lists[l]) {
        if (point_shape_distance(p.shape, bb.centre_W) - bb.radius > limit) continue;
        ShapeDistance best;
        best.distance = kInf;
        int best_e = -1;
        for (int e = bb.first; e < bb.first + bb.count; ++e) {
          const ConvexShape& s = world_shape(e);
          if (point_shape_distance(p.shape, s.X_WS.p) - elements_[e].bound >=
              std::min(best.distance, limit + 1e-12)) {
            continue;
          }
          const ShapeDistance d = shape_distance(s, p.shape);
          if (d.distance < best.distance) {
            best = d;
            best_e = e;
          }
        }
        if (best_e < 0 || best.distance > limit) continue;
        ProximityPair pp;
        pp.body = b;
        pp.shape = elements_[best_e].shape;
        pp.obstacle = p.obstacle;
        pp.p_robot = best.p_A;
        pp.p_obstacle = best.p_B;
        pp.normal = best.normal;
        pp.distance = best.distance;
        out.push_back(pp);
      }
    }
    if (const DistanceField* field = against.field ? space_->field() : nullptr) {
      if (field->lower_bound(bb.centre_W) - bb.radius <= limit) {
        VoxelHit best;
        int best_e = -1;
        for (int e = bb.first; e < bb.first + bb.count; ++e) {
          VoxelHit hit;
          element_voxels(e, std::min(limit, best.d), true, hit);
          if (hit.d < best.d && hit.points) {
            best = hit;
            best_e = e;
          }
        }
        if (best_e >= 0 && best.d <= limit) {
          ProximityPair pp;
          pp.body = b;
          pp.shape = elements_[best_e].shape;
          pp.obstacle = best.obstacle;
          pp.distance = best.d;
          const Eigen::Vector3d v = best.p_robot - best.p_voxel;
          const double len = v.norm();
          // Normal from the voxel toward the robot; inside a voxel, away from the voxel's centre.
          pp.normal = len > 1e-12 ? Eigen::Vector3d((best.d >= 0.0 ? 1.0 : -1.0) * v / len)
                                  : Eigen::Vector3d::UnitZ();
          pp.p_robot = best.p_robot;
          pp.p_obstacle = best.p_robot - best.d * pp.normal;
          out.push_back(pp);
        }
      }
    }
    if (!options.per_obstacle && out.size() > body_start + 1) {
      std::size_t keep = body_start;
      for (std::size_t i = body_start + 1; i < out.size(); ++i) {
        if (out[i].distance < out[keep].distance) keep = i;
      }
      out[body_start] = out[keep];
      out.resize(body_start + 1);
    }
  }
  if (!options.self) return;
  for (const auto& [a, b] : self_pairs_) {
    const BodyBound& A = bodies_[a];
    const BodyBound& B = bodies_[b];
    if ((A.centre_W - B.centre_W).norm() - A.radius - B.radius > limit) continue;
    ShapeDistance best;
    best.distance = kInf;
    int bi = -1;
    for (int i = A.first; i < A.first + A.count; ++i) {
      const ConvexShape& si = world_shape(i);
      for (int j = B.first; j < B.first + B.count; ++j) {
        const ConvexShape& sj = world_shape(j);
        if ((si.X_WS.p - sj.X_WS.p).norm() - elements_[i].bound - elements_[j].bound >= best.distance)
          continue;
        const ShapeDistance d = shape_distance(si, sj);
        if (d.distance < best.distance) {
          best = d;
          bi = i;
        }
      }
    }
    if (bi < 0 || best.distance > limit) continue;
    ProximityPair pp;
    pp.body = a;
    pp.shape = elements_[bi].shape;
    pp.other_body = b;
    pp.obstacle = -1;
    pp.p_robot = best.p_A;
    pp.p_obstacle = best.p_B;
    pp.normal = best.normal;
    pp.distance = best.distance;
    out.push_back(pp);
  }
}

const std::string& CollisionChecker::link_name(int shape) const {
  return model_->frames()[model_->collision_shapes()[shape].frame].name;
}

std::string CollisionChecker::describe(const StateCheck& c) const {
  auto mm = [](double d) { return fmt::format("{:.1f} mm", 1000.0 * d); };
  const std::string margin =
      options_.margin > 0.0 ? fmt::format(", below the margin of {}", mm(options_.margin)) : std::string();
  switch (c.status) {
    case Validity::OutsideJointLimits: {
      const Joint& j = model_->joints()[c.joint];
      return fmt::format("joint '{}' is outside its limits [{}, {}]", j.name, j.lower, j.upper);
    }
    case Validity::WorldCollision:
      return fmt::format("link '{}' is in collision with obstacle '{}' (signed distance {}{})",
                         link_name(c.shape),
                         c.obstacle >= 0 ? space_->obstacle_name(c.obstacle) : std::string("?"),
                         mm(c.world_clearance), margin);
    case Validity::SelfCollision:
      return fmt::format("link '{}' is in collision with link '{}' (signed distance {}{})",
                         link_name(c.shape), link_name(c.other_shape), mm(c.self_clearance), margin);
    case Validity::Valid:
      break;
  }
  if (c.shape < 0 || !std::isfinite(c.clearance)) return "nothing to collide with";
  if (c.other_shape >= 0) {
    return fmt::format("clearance {} (link '{}' to link '{}')", mm(c.clearance), link_name(c.shape),
                       link_name(c.other_shape));
  }
  return fmt::format("clearance {} (link '{}' to obstacle '{}')", mm(c.clearance), link_name(c.shape),
                     c.obstacle >= 0 ? space_->obstacle_name(c.obstacle) : std::string("?"));
}

}  // namespace nullspace
