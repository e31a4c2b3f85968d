#include "nullspace/world/shape_distance.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace nullspace {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kTiny = 1e-14;

using Vec3 = Eigen::Vector3d;

/// Any unit vector perpendicular to u (u unit or zero).
Vec3 perpendicular(const Vec3& u) {
  const Vec3 a = std::abs(u.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
  Vec3 p = u.cross(a);
  const double n = p.norm();
  return n > kTiny ? Vec3(p / n) : Vec3::UnitZ();
}

Vec3 unit_or(const Vec3& v, const Vec3& fallback) {
  const double n = v.norm();
  return n > kTiny ? Vec3(v / n) : fallback;
}

// ---------------------------------------------------------------------------------------
// Separating-axis overlap: the smallest translation of A along one of the candidate axes that
// separates A from B. For two boxes and the 15 axes of their faces and edge pairs this is the
// exact penetration depth; for other pairs it is an upper bound on it.
struct Overlap {
  double depth = kInf;
  Vec3 normal = Vec3::UnitZ();  // from B toward A
};

void overlap_along(const ConvexShape& A, const ConvexShape& B, const Vec3& axis, Overlap& best) {
  const double n = axis.norm();
  if (n < 1e-9) return;
  const Vec3 u = axis / n;
  const double maxA = A.support(u).dot(u), minA = A.support(-u).dot(u);
  const double maxB = B.support(u).dot(u), minB = B.support(-u).dot(u);
  const double push_plus = maxB - minA;   // move A along +u until its minimum clears B's maximum
  const double push_minus = maxA - minB;  // move A along −u
  if (push_plus < best.depth) best = {push_plus, u};
  if (push_minus < best.depth) best = {push_minus, -u};
}

ShapeDistance penetration_result(const ConvexShape& A, const Overlap& o) {
  ShapeDistance r;
  r.distance = -std::max(o.depth, 0.0);
  r.normal = o.normal;
  r.p_A = A.support(-o.normal);                       // A's deepest point toward B
  r.p_B = r.p_A + std::max(o.depth, 0.0) * o.normal;  // p_A − p_B = distance·normal
  return r;
}

// ---------------------------------------------------------------------------------------
// Closest point of a simplex to the origin (GJK's sub-algorithm, by Voronoi regions as in
// Ericson, "Real-Time Collision Detection", 2005, §5.1). Reduces the simplex to the vertices
// the closest point depends on; returns false if the origin is inside a tetrahedron.
struct SimplexVertex {
  Vec3 w, a, b;  // w = a − b
};

struct Simplex {
  std::array<SimplexVertex, 4> v;
  std::array<double, 4> lambda{};
  int n = 0;

  Vec3 point() const {
    Vec3 p = Vec3::Zero();
    for (int i = 0; i < n; ++i) p += lambda[i] * v[i].w;
    return p;
  }
  // Keeps the listed vertices (indices increasing) with new weights, in place.
  void keep(std::initializer_list<std::pair<int, double>> items) {
    int k = 0;
    for (const auto& [i, l] : items) {
      if (k != i) v[k] = v[i];
      lambda[k] = l;
      ++k;
    }
    n = k;
  }
};

void closest_segment(Simplex& s, int i, int j) {
  const Vec3& A = s.v[i].w;
  const Vec3& B = s.v[j].w;
  const Vec3 ab = B - A;
  const double denom = ab.squaredNorm();
  double t = denom > kTiny ? -A.dot(ab) / denom : 0.0;
  if (t <= 0.0) {
    s.keep({{i, 1.0}});
  } else if (t >= 1.0) {
    s.keep({{j, 1.0}});
  } else {
    s.keep({{i, 1.0 - t}, {j, t}});
  }
}

void closest_triangle(Simplex& s, int ia, int ib, int ic) {
  const Vec3& a = s.v[ia].w;
  const Vec3& b = s.v[ib].w;
  const Vec3& c = s.v[ic].w;
  const Vec3 ab = b - a, ac = c - a, ap = -a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return s.keep({{ia, 1.0}});
  const Vec3 bp = -b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return s.keep({{ib, 1.0}});
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    const double v = d1 / (d1 - d3);
    return s.keep({{ia, 1.0 - v}, {ib, v}});
  }
  const Vec3 cp = -c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return s.keep({{ic, 1.0}});
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    const double w = d2 / (d2 - d6);
    return s.keep({{ia, 1.0 - w}, {ic, w}});
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    return s.keep({{ib, 1.0 - w}, {ic, w}});
  }
  const double denom = va + vb + vc;
  if (std::abs(denom) < kTiny) {  // degenerate triangle: fall back to its longest edge
    closest_segment(s, ia, ib);
    return;
  }
  const double v = vb / denom, w = vc / denom;
  s.keep({{ia, 1.0 - v - w}, {ib, v}, {ic, w}});
}

// Whether the origin and d lie on opposite sides of the plane through a, b, c.
bool origin_outside_face(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) {
  const Vec3 n = (b - a).cross(c - a);
  const double sign_o = (-a).dot(n);
  const double sign_d = (d - a).dot(n);
  // A flat tetrahedron (d on the face's plane) cannot contain the origin strictly: test the face.
  if (std::abs(sign_d) <= 1e-12 * n.norm() * (d - a).norm()) return true;
  return sign_o * sign_d < 0.0;
}

bool closest_tetrahedron(Simplex& s) {
  const Vec3 a = s.v[0].w, b = s.v[1].w, c = s.v[2].w, d = s.v[3].w;
  const int faces[4][4] = {{0, 1, 2, 3}, {0, 1, 3, 2}, {0, 2, 3, 1}, {1, 2, 3, 0}};
  const Vec3 pts[4] = {a, b, c, d};
  double best = kInf;
  Simplex best_s = s;
  bool outside_any = false;
  for (const auto& f : faces) {
    if (!origin_outside_face(pts[f[0]], pts[f[1]], pts[f[2]], pts[f[3]])) continue;
    outside_any = true;
    Simplex t = s;
    closest_triangle(t, f[0], f[1], f[2]);
    const double dist = t.point().squaredNorm();
    if (dist < best) {
      best = dist;
      best_s = t;
    }
  }
  if (!outside_any) return false;
  s = best_s;
  return true;
}

// ---------------------------------------------------------------------------------------
// Pairs, each with A of the first type named.

ShapeDistance point_core_vs(const Vec3& c, double r, const ConvexShape& B) {
  ShapeDistance out;
  Vec3 q, n;
  const double d = point_shape_distance(B, c, &q, &n);
  out.distance = d - r;
  out.normal = n;
  out.p_B = q;
  out.p_A = c - r * n;
  return out;
}

// Segment [a, b] with radius r (a capsule, or a box edge with r = 0) against B.
ShapeDistance segment_core_vs(const Vec3& a, const Vec3& b, double r, const ConvexShape& B) {
  double t = 0.0;
  const Transform X_SW = B.X_WS.inverse();
  const Vec3 a_S = X_SW * a, b_S = X_SW * b;
  switch (B.type) {
    case ConvexShape::Type::Box:
      geometry::segment_box(a_S, b_S, B.half_extents, t);
      break;
    case ConvexShape::Type::Cylinder:
      geometry::segment_cylinder(a_S, b_S, B.radius, B.half_length, t);
      break;
    default:
      break;  // spheres and capsules are handled by the caller
  }
  return point_core_vs(a + t * (b - a), r, B);
}

ShapeDistance capsule_capsule(const Vec3& a1, const Vec3& b1, double r1, const Vec3& a2, const Vec3& b2,
                              double r2) {
  double s = 0.0, t = 0.0;
  geometry::segment_segment(a1, b1, a2, b2, s, t);
  const Vec3 c1 = a1 + s * (b1 - a1), c2 = a2 + t * (b2 - a2);
  const Vec3 d = c1 - c2;
  const double len = d.norm();
  ShapeDistance out;
  if (len > kTiny) {
    out.normal = d / len;
  } else {
    const Vec3 n = (b1 - a1).cross(b2 - a2);
    out.normal = n.norm() > kTiny ? Vec3(n.normalized()) : perpendicular(unit_or(b1 - a1, Vec3::UnitZ()));
  }
  out.distance = len - r1 - r2;
  out.p_A = c1 - r1 * out.normal;
  out.p_B = c2 + r2 * out.normal;
  return out;
}

std::array<Vec3, 8> box_vertices(const ConvexShape& box) {
  std::array<Vec3, 8> v;
  for (int i = 0; i < 8; ++i) {
    const Vec3 s((i & 1) ? 1.0 : -1.0, (i & 2) ? 1.0 : -1.0, (i & 4) ? 1.0 : -1.0);
    v[i] = box.X_WS * Vec3(s.cwiseProduct(box.half_extents));
  }
  return v;
}

ShapeDistance box_box(const ConvexShape& A, const ConvexShape& B) {
  Overlap o;
  for (int i = 0; i < 3; ++i) {
    overlap_along(A, B, A.X_WS.R.col(i), o);
    overlap_along(A, B, B.X_WS.R.col(i), o);
    for (int j = 0; j < 3; ++j) overlap_along(A, B, A.X_WS.R.col(i).cross(B.X_WS.R.col(j)), o);
  }
  if (o.depth >= 0.0) return penetration_result(A, o);
  // Separated: the closest points lie on an edge of A or an edge of B (a face-interior point
  // of one is matched by a vertex, hence an edge endpoint, of the other).
  ShapeDistance best;
  best.distance = kInf;
  for (int pass = 0; pass < 2; ++pass) {
    const ConvexShape& E = pass == 0 ? A : B;  // edges from
    const ConvexShape& F = pass == 0 ? B : A;  // against
    const auto v = box_vertices(E);
    for (int i = 0; i < 8; ++i) {
      for (int k = 0; k < 3; ++k) {
        if (i & (1 << k)) continue;
        ShapeDistance d = segment_core_vs(v[i], v[i | (1 << k)], 0.0, F);
        if (d.distance < best.distance) {
          if (pass == 1) {
            std::swap(d.p_A, d.p_B);
            d.normal = -d.normal;
          }
          best = d;
        }
      }
    }
  }
  return best;
}

ShapeDistance convex_by_gjk(const ConvexShape& A, const ConvexShape& B) {
  ShapeDistance out;
  double d = 0.0;
  if (geometry::gjk_distance(A, B, d, out.p_A, out.p_B) && d > 1e-12) {
    out.distance = d;
    out.normal = (out.p_A - out.p_B) / d;
    return out;
  }
  Overlap o;
  for (const ConvexShape* S : {&A, &B}) {
    if (S->type == ConvexShape::Type::Box) {
      for (int i = 0; i < 3; ++i) overlap_along(A, B, S->X_WS.R.col(i), o);
    } else {
      overlap_along(A, B, S->X_WS.R.col(2), o);
    }
  }
  const Vec3 za = A.X_WS.R.col(2), zb = B.X_WS.R.col(2);
  for (int i = 0; i < 3; ++i) {
    overlap_along(A, B, A.X_WS.R.col(i).cross(zb), o);
    overlap_along(A, B, B.X_WS.R.col(i).cross(za), o);
  }
  overlap_along(A, B, A.X_WS.p - B.X_WS.p, o);
  // Radial direction from each cylinder's axis toward the other shape's centre.
  for (int pass = 0; pass < 2; ++pass) {
    const ConvexShape& C = pass == 0 ? B : A;
    const ConvexShape& O = pass == 0 ? A : B;
    if (C.type != ConvexShape::Type::Cylinder) continue;
    const Vec3 z = C.X_WS.R.col(2);
    const Vec3 rel = O.X_WS.p - C.X_WS.p;
    overlap_along(A, B, rel - rel.dot(z) * z, o);
  }
  return penetration_result(A, o);
}

ShapeDistance swapped(ShapeDistance d) {
  std::swap(d.p_A, d.p_B);
  d.normal = -d.normal;
  return d;
}

void capsule_ends(const ConvexShape& c, Vec3& a, Vec3& b) {
  const Vec3 z = c.X_WS.R.col(2) * c.half_length;
  a = c.X_WS.p - z;
  b = c.X_WS.p + z;
}

// A pair with a hull and no sphere (spheres go through point_shape_distance). GJK on the
// shapes with a capsule reduced to its segment; the capsule's radius is then subtracted, which
// is exact while the segment is outside the other shape. Overlapping cores: separating-axis
// overlap along the hulls' face normals, the other shape's axes and the centre line.
ShapeDistance hull_pair(const ConvexShape& A, const ConvexShape& B) {
  using T = ConvexShape::Type;
  ConvexShape a = A, b = B;
  const double ra = A.type == T::Capsule ? A.radius : 0.0;
  const double rb = B.type == T::Capsule ? B.radius : 0.0;
  a.radius = A.type == T::Capsule ? 0.0 : A.radius;
  b.radius = B.type == T::Capsule ? 0.0 : B.radius;
  ShapeDistance out;
  double d = 0.0;
  Vec3 pa, pb;
  if (geometry::gjk_distance(a, b, d, pa, pb) && d > 1e-12) {
    out.normal = (pa - pb) / d;
    out.distance = d - ra - rb;
    out.p_A = pa - ra * out.normal;
    out.p_B = pb + rb * out.normal;
    return out;
  }
  Overlap o;
  for (const ConvexShape* S : {&A, &B}) {
    switch (S->type) {
      case T::Hull:
        for (const Vec3& n : S->hull->normals) overlap_along(A, B, S->X_WS.R * n, o);
        break;
      case T::Box:
        for (int i = 0; i < 3; ++i) overlap_along(A, B, S->X_WS.R.col(i), o);
        break;
      default:
        overlap_along(A, B, S->X_WS.R.col(2), o);
        break;
    }
  }
  overlap_along(A, B, A.X_WS.p - B.X_WS.p, o);
  return penetration_result(A, o);
}

}  // namespace

// ---------------------------------------------------------------------------------------
ConvexShape ConvexShape::sphere(const Eigen::Vector3d& c, double r) {
  ConvexShape s;
  s.type = Type::Sphere;
  s.X_WS.p = c;
  s.radius = r;
  return s;
}

ConvexShape ConvexShape::capsule(const Transform& X, double r, double half_length) {
  ConvexShape s;
  s.type = Type::Capsule;
  s.X_WS = X;
  s.radius = r;
  s.half_length = half_length;
  return s;
}

ConvexShape ConvexShape::box(const Transform& X, const Eigen::Vector3d& half_extents) {
  ConvexShape s;
  s.type = Type::Box;
  s.X_WS = X;
  s.half_extents = half_extents;
  return s;
}

ConvexShape ConvexShape::cylinder(const Transform& X, double r, double half_length) {
  ConvexShape s;
  s.type = Type::Cylinder;
  s.X_WS = X;
  s.radius = r;
  s.half_length = half_length;
  return s;
}

ConvexShape ConvexShape::convex_hull(const Transform& X, const ConvexHull* hull) {
  ConvexShape s;
  s.type = Type::Hull;
  s.X_WS = X;
  s.hull = hull;
  s.radius = hull->radius;
  return s;
}

double ConvexShape::bounding_radius() const {
  switch (type) {
    case Type::Sphere:
      return radius;
    case Type::Capsule:
      return radius + half_length;
    case Type::Box:
      return half_extents.norm();
    case Type::Cylinder:
      return std::hypot(radius, half_length);
    case Type::Hull:
      return hull->radius;
  }
  return 0.0;
}

Eigen::Vector3d ConvexShape::support(const Eigen::Vector3d& u) const {
  const Vec3 u_S = X_WS.R.transpose() * u;
  Vec3 s_S = Vec3::Zero();
  switch (type) {
    case Type::Sphere:
      s_S = radius * unit_or(u_S, Vec3::UnitZ());
      break;
    case Type::Capsule:
      s_S = radius * unit_or(u_S, Vec3::UnitZ());
      s_S.z() += u_S.z() >= 0.0 ? half_length : -half_length;
      break;
    case Type::Box:
      for (int k = 0; k < 3; ++k) s_S[k] = u_S[k] >= 0.0 ? half_extents[k] : -half_extents[k];
      break;
    case Type::Cylinder: {
      const double rho = std::hypot(u_S.x(), u_S.y());
      if (rho > kTiny) {
        s_S.x() = radius * u_S.x() / rho;
        s_S.y() = radius * u_S.y() / rho;
      }
      s_S.z() = u_S.z() >= 0.0 ? half_length : -half_length;
      break;
    }
    case Type::Hull:
      s_S = hull->support(u_S);
      break;
  }
  return X_WS * s_S;
}

double point_shape_distance(const ConvexShape& S, const Eigen::Vector3d& p, Eigen::Vector3d* closest,
                            Eigen::Vector3d* normal) {
  switch (S.type) {
    case ConvexShape::Type::Sphere: {
      const Vec3 d = p - S.X_WS.p;
      const double len = d.norm();
      const Vec3 n = len > kTiny ? Vec3(d / len) : Vec3::UnitZ();
      if (closest) *closest = S.X_WS.p + S.radius * n;
      if (normal) *normal = n;
      return len - S.radius;
    }
    case ConvexShape::Type::Capsule: {
      Vec3 a, b;
      capsule_ends(S, a, b);
      const Vec3 ab = b - a;
      const double L2 = ab.squaredNorm();
      const double t = L2 > kTiny ? std::clamp((p - a).dot(ab) / L2, 0.0, 1.0) : 0.0;
      const Vec3 c = a + t * ab;
      const Vec3 d = p - c;
      const double len = d.norm();
      const Vec3 n = len > kTiny ? Vec3(d / len) : perpendicular(unit_or(ab, Vec3::UnitZ()));
      if (closest) *closest = c + S.radius * n;
      if (normal) *normal = n;
      return len - S.radius;
    }
    case ConvexShape::Type::Box:
    case ConvexShape::Type::Cylinder: {
      const Vec3 p_S = S.X_WS.R.transpose() * (p - S.X_WS.p);
      Vec3 c_S, n_S;
      const double d = S.type == ConvexShape::Type::Box
                           ? geometry::point_box(p_S, S.half_extents, &c_S, &n_S)
                           : geometry::point_cylinder(p_S, S.radius, S.half_length, &c_S, &n_S);
      if (closest) *closest = S.X_WS * c_S;
      if (normal) *normal = S.X_WS.R * n_S;
      return d;
    }
    case ConvexShape::Type::Hull: {
      const Vec3 p_S = S.X_WS.R.transpose() * (p - S.X_WS.p);
      int face = -1;
      const double s = S.hull->plane_distance(p_S, &face);
      if (s <= 0.0 && face >= 0) {
        // Inside a convex polytope the nearest face plane is the nearest surface point.
        const Vec3 n = S.hull->normals[face];
        if (closest) *closest = S.X_WS * Vec3(p_S - s * n);
        if (normal) *normal = S.X_WS.R * n;
        return s;
      }
      double d = 0.0;
      Vec3 on_hull, on_point;
      const Vec3 face_normal = S.X_WS.R * S.hull->normals[face];
      if (geometry::gjk_distance(S, ConvexShape::sphere(p, 0.0), d, on_hull, on_point)) {
        d = (p - on_hull).norm();
      } else {  // on the surface to rounding
        d = s;
        on_hull = p - s * face_normal;
      }
      const Vec3 n = d > kTiny ? Vec3((p - on_hull) / d) : face_normal;
      if (closest) *closest = on_hull;
      if (normal) *normal = n;
      return std::max(d, s);
    }
  }
  return kInf;
}

ShapeDistance shape_distance(const ConvexShape& A, const ConvexShape& B) {
  using T = ConvexShape::Type;
  if ((A.type == T::Hull || B.type == T::Hull) && A.type != T::Sphere && B.type != T::Sphere) {
    return hull_pair(A, B);
  }
  if (A.type == T::Sphere) {
    if (B.type == T::Sphere) {
      ShapeDistance out;
      const Vec3 d = A.X_WS.p - B.X_WS.p;
      const double len = d.norm();
      out.normal = len > kTiny ? Vec3(d / len) : Vec3::UnitZ();
      out.distance = len - A.radius - B.radius;
      out.p_A = A.X_WS.p - A.radius * out.normal;
      out.p_B = B.X_WS.p + B.radius * out.normal;
      return out;
    }
    return point_core_vs(A.X_WS.p, A.radius, B);
  }
  if (B.type == T::Sphere) return swapped(point_core_vs(B.X_WS.p, B.radius, A));
  if (A.type == T::Capsule) {
    Vec3 a, b;
    capsule_ends(A, a, b);
    if (B.type == T::Capsule) {
      Vec3 c, d;
      capsule_ends(B, c, d);
      return capsule_capsule(a, b, A.radius, c, d, B.radius);
    }
    return segment_core_vs(a, b, A.radius, B);
  }
  if (B.type == T::Capsule) {
    Vec3 a, b;
    capsule_ends(B, a, b);
    return swapped(segment_core_vs(a, b, B.radius, A));
  }
  if (A.type == T::Box && B.type == T::Box) return box_box(A, B);
  return convex_by_gjk(A, B);
}

// ---------------------------------------------------------------------------------------
namespace geometry {

double point_box(const Eigen::Vector3d& p, const Eigen::Vector3d& h, Eigen::Vector3d* closest,
                 Eigen::Vector3d* normal) {
  const Vec3 q = p.cwiseAbs() - h;
  if (q.maxCoeff() > 0.0) {
    const Vec3 c = p.cwiseMax(-h).cwiseMin(h);
    const Vec3 d = p - c;
    const double len = d.norm();
    if (closest) *closest = c;
    if (normal) *normal = d / len;
    return len;
  }
  int k = 0;
  q.maxCoeff(&k);
  const double s = p[k] >= 0.0 ? 1.0 : -1.0;
  if (closest) {
    *closest = p;
    (*closest)[k] = s * h[k];
  }
  if (normal) *normal = s * Vec3::Unit(k);
  return q[k];
}

double point_cylinder(const Eigen::Vector3d& p, double r, double hz, Eigen::Vector3d* closest,
                      Eigen::Vector3d* normal) {
  const double rho = std::hypot(p.x(), p.y());
  const double ux = rho > kTiny ? p.x() / rho : 1.0;
  const double uy = rho > kTiny ? p.y() / rho : 0.0;
  const double dr = rho - r;
  const double dz = std::abs(p.z()) - hz;
  const double sz = p.z() >= 0.0 ? 1.0 : -1.0;
  if (dr > 0.0 || dz > 0.0) {
    const double rc = std::min(rho, r);
    const Vec3 c(ux * rc, uy * rc, std::clamp(p.z(), -hz, hz));
    const Vec3 d = p - c;
    const double len = d.norm();
    if (closest) *closest = c;
    if (normal) *normal = d / len;
    return len;
  }
  if (dr > dz) {
    if (closest) *closest = Vec3(ux * r, uy * r, p.z());
    if (normal) *normal = Vec3(ux, uy, 0.0);
    return dr;
  }
  if (closest) *closest = Vec3(p.x(), p.y(), sz * hz);
  if (normal) *normal = Vec3(0.0, 0.0, sz);
  return dz;
}

double segment_segment(const Eigen::Vector3d& p1, const Eigen::Vector3d& q1, const Eigen::Vector3d& p2,
                       const Eigen::Vector3d& q2, double& s, double& t) {
  // Ericson, "Real-Time Collision Detection", §5.1.9.
  const Vec3 d1 = q1 - p1, d2 = q2 - p2, r = p1 - p2;
  const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
  constexpr double eps = 1e-20;
  if (a <= eps && e <= eps) {
    s = t = 0.0;
  } else if (a <= eps) {
    s = 0.0;
    t = std::clamp(f / e, 0.0, 1.0);
  } else {
    const double c = d1.dot(r);
    if (e <= eps) {
      t = 0.0;
      s = std::clamp(-c / a, 0.0, 1.0);
    } else {
      const double b = d1.dot(d2);
      const double denom = a * e - b * b;
      s = denom > eps * a * e ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;
      t = (b * s + f) / e;
      if (t < 0.0) {
        t = 0.0;
        s = std::clamp(-c / a, 0.0, 1.0);
      } else if (t > 1.0) {
        t = 1.0;
        s = std::clamp((b - c) / a, 0.0, 1.0);
      }
    }
  }
  return ((p1 + s * d1) - (p2 + t * d2)).squaredNorm();
}

double segment_box(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& h,
                   double& t_best) {
  const Vec3 d = b - a;
  // Part of the segment inside the closed box (slab clipping).
  double t_in = 0.0, t_out = 1.0;
  bool hits = true;
  for (int k = 0; k < 3 && hits; ++k) {
    if (std::abs(d[k]) < kTiny) {
      if (std::abs(a[k]) > h[k]) hits = false;
    } else {
      double t1 = (-h[k] - a[k]) / d[k], t2 = (h[k] - a[k]) / d[k];
      if (t1 > t2) std::swap(t1, t2);
      t_in = std::max(t_in, t1);
      t_out = std::min(t_out, t2);
      if (t_in > t_out) hits = false;
    }
  }
  if (hits) {
    // Inside: minimize g(t) = max_k (|p_k(t)| − h_k), convex piecewise linear; its minimum is
    // at an end of [t_in, t_out] or where two of the six affine pieces ±p_k − h_k cross.
    auto g = [&](double t) { return ((a + t * d).cwiseAbs() - h).maxCoeff(); };
    double best = g(t_in);
    t_best = t_in;
    const double go = g(t_out);
    if (go < best) {
      best = go;
      t_best = t_out;
    }
    for (int i = 0; i < 6; ++i) {
      for (int j = i + 1; j < 6; ++j) {
        const int ki = i / 2, kj = j / 2;
        const double si = (i % 2) ? -1.0 : 1.0, sj = (j % 2) ? -1.0 : 1.0;
        const double den = si * d[ki] - sj * d[kj];
        if (std::abs(den) < kTiny) continue;
        const double t = (h[ki] - h[kj] - si * a[ki] + sj * a[kj]) / den;
        if (t <= t_in || t >= t_out) continue;
        const double gt = g(t);
        if (gt < best) {
          best = gt;
          t_best = t;
        }
      }
    }
    return best;
  }
  // Outside: f²(t) = Σ_k max(0, |p_k(t)| − h_k)² is convex and quadratic between the
  // parameters where the segment crosses a slab boundary; minimize each piece exactly.
  std::array<double, 8> ts;
  int n = 0;
  ts[n++] = 0.0;
  for (int k = 0; k < 3; ++k) {
    if (std::abs(d[k]) < kTiny) continue;
    for (double bound : {-h[k], h[k]}) {
      const double t = (bound - a[k]) / d[k];
      if (t > 0.0 && t < 1.0) ts[n++] = t;
    }
  }
  ts[n++] = 1.0;
  for (int i = 1; i < n; ++i) {  // insertion sort of at most 8 values
    for (int j = i; j > 0 && ts[j] < ts[j - 1]; --j) std::swap(ts[j], ts[j - 1]);
  }
  auto f2 = [&](double t) {
    const Vec3 q = (a + t * d).cwiseAbs() - h;
    return q.cwiseMax(0.0).squaredNorm();
  };
  double best = kInf;
  t_best = 0.0;
  for (int i = 0; i + 1 < n; ++i) {
    const double t0 = ts[i], t1 = ts[i + 1];
    const Vec3 pm = a + 0.5 * (t0 + t1) * d;
    double A = 0.0, B = 0.0;
    for (int k = 0; k < 3; ++k) {
      double c = 0.0;
      if (pm[k] > h[k]) {
        c = h[k];
      } else if (pm[k] < -h[k]) {
        c = -h[k];
      } else {
        continue;
      }
      A += d[k] * d[k];
      B += d[k] * (a[k] - c);
    }
    double t = A > kTiny ? std::clamp(-B / A, t0, t1) : t0;
    for (double cand : {t, t0, t1}) {
      const double v = f2(cand);
      if (v < best) {
        best = v;
        t_best = cand;
      }
    }
  }
  return std::sqrt(best);
}

double segment_cylinder(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double r, double hz,
                        double& t_best) {
  // The cylinder's signed distance is convex, hence unimodal along the segment: golden-section search.
  const Vec3 d = b - a;
  auto f = [&](double t) { return point_cylinder(a + t * d, r, hz); };
  constexpr double kInvPhi = 0.6180339887498949;
  double lo = 0.0, hi = 1.0;
  double x1 = hi - kInvPhi * (hi - lo), x2 = lo + kInvPhi * (hi - lo);
  double f1 = f(x1), f2 = f(x2);
  const double tol = 1e-11 / std::max(1e-3, d.norm());
  while (hi - lo > tol) {
    if (f1 <= f2) {
      hi = x2;
      x2 = x1;
      f2 = f1;
      x1 = hi - kInvPhi * (hi - lo);
      f1 = f(x1);
    } else {
      lo = x1;
      x1 = x2;
      f1 = f2;
      x2 = lo + kInvPhi * (hi - lo);
      f2 = f(x2);
    }
  }
  t_best = 0.5 * (lo + hi);
  double best = f(t_best);
  for (double t : {0.0, 1.0}) {
    const double v = f(t);
    if (v < best) {
      best = v;
      t_best = t;
    }
  }
  return best;
}

bool gjk_distance(const ConvexShape& A, const ConvexShape& B, double& distance, Eigen::Vector3d& p_A,
                  Eigen::Vector3d& p_B) {
  Simplex s;
  Vec3 v = A.X_WS.p - B.X_WS.p;
  if (v.squaredNorm() < kTiny) v = Vec3::UnitX();
  constexpr int kMaxIterations = 128;
  constexpr double kAbsTol = 1e-10;  // m: stop when the distance bounds are this close
  double prev = kInf;
  for (int it = 0; it < kMaxIterations; ++it) {
    SimplexVertex w;
    w.a = A.support(-v);
    w.b = B.support(v);
    w.w = w.a - w.b;
    const double vv = v.norm();
    // v·w / |v| is a lower bound on the distance, |v| an upper bound.
    if (s.n > 0 && vv - v.dot(w.w) / vv <= kAbsTol) break;
    bool duplicate = false;
    for (int i = 0; i < s.n; ++i) duplicate = duplicate || (s.v[i].w - w.w).squaredNorm() < 1e-24;
    if (duplicate) break;
    s.v[s.n] = w;
    s.lambda[s.n] = 0.0;
    ++s.n;
    switch (s.n) {
      case 1:
        s.lambda[0] = 1.0;
        break;
      case 2:
        closest_segment(s, 0, 1);
        break;
      case 3:
        closest_triangle(s, 0, 1, 2);
        break;
      case 4:
        if (!closest_tetrahedron(s)) return false;
        break;
    }
    v = s.point();
    const double d2 = v.squaredNorm();
    if (d2 < 1e-24) return false;
    if (d2 >= prev) break;  // no progress (numerical floor)
    prev = d2;
  }
  p_A = Vec3::Zero();
  p_B = Vec3::Zero();
  for (int i = 0; i < s.n; ++i) {
    p_A += s.lambda[i] * s.v[i].a;
    p_B += s.lambda[i] * s.v[i].b;
  }
  distance = (p_A - p_B).norm();
  return true;
}

}  // namespace geometry
}  // namespace nullspace
