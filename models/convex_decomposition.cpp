#include "nullspace/models/convex_decomposition.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <map>
#include <utility>

#include "nullspace/models/error.hpp"

namespace nullspace {
namespace {

using Vec3 = Eigen::Vector3d;
using Triangle = std::array<Vec3, 3>;

struct Part {
  std::vector<Triangle> triangles;
  std::vector<Vec3> points;  // the triangles' corners, each once
  double hull_volume = 0.0;
  bool final = false;
};

// Each point once.
std::vector<Vec3> corners_of(std::vector<Vec3> p) {
  const auto less = [](const Vec3& a, const Vec3& b) {
    return std::lexicographical_compare(a.data(), a.data() + 3, b.data(), b.data() + 3);
  };
  std::sort(p.begin(), p.end(), less);
  p.erase(std::unique(p.begin(), p.end()), p.end());
  return p;
}

std::vector<Vec3> corners(const std::vector<Triangle>& triangles) {
  std::vector<Vec3> p;
  p.reserve(3 * triangles.size());
  for (const Triangle& t : triangles) p.insert(p.end(), t.begin(), t.end());
  return corners_of(std::move(p));
}

// The hull volume of points, or −1 where they span no volume (such a half cannot be a part).
double hull_volume(const std::vector<Vec3>& points) {
  const double v = convex_hull_volume(points);
  return v > 0.0 ? v : -1.0;
}

// True when every triangle of the part has all the part's points on one side of its plane (to a
// thousandth of the part's size, 0.3 mm on a 30 cm link): its surface is convex to that, and no
// cut can shrink its hull by more.
bool convex(const Part& part) {
  Vec3 lower = Vec3::Constant(1e300), upper = Vec3::Constant(-1e300);
  for (const Vec3& p : part.points) {
    lower = lower.cwiseMin(p);
    upper = upper.cwiseMax(p);
  }
  const double size = std::max((upper - lower).maxCoeff(), 1e-12), tol = 1e-3 * size;
  for (const Triangle& t : part.triangles) {
    const Vec3 n = (t[1] - t[0]).cross(t[2] - t[0]);
    const double area2 = n.norm();
    if (area2 < 1e-12 * size * size) continue;  // a sliver of a cut says nothing
    const Vec3 u = n / area2;
    const double d = u.dot(t[0]);
    double below = 0.0, above = 0.0;
    for (const Vec3& p : part.points) {
      const double s = u.dot(p) - d;
      below = std::min(below, s);
      above = std::max(above, s);
    }
    if (below < -tol && above > tol) return false;
  }
  return true;
}

// Sutherland–Hodgman against one half-space { x : side · (n·x − d) <= 0 }, then a fan.
void clip(const Triangle& t, const Vec3& n, double d, double side, std::vector<Triangle>& out) {
  std::array<Vec3, 4> poly;
  int count = 0;
  for (int i = 0; i < 3; ++i) {
    const Vec3& a = t[i];
    const Vec3& b = t[(i + 1) % 3];
    const double sa = side * (n.dot(a) - d), sb = side * (n.dot(b) - d);
    if (sa <= 0.0) poly[count++] = a;
    if ((sa < 0.0 && sb > 0.0) || (sa > 0.0 && sb < 0.0)) poly[count++] = a + sa / (sa - sb) * (b - a);
  }
  for (int i = 1; i + 1 < count; ++i) out.push_back({poly[0], poly[i], poly[i + 1]});
}

// The cap a cut leaves on one connected piece of the cross-section: the 2-D convex hull of the
// points where the surface meets the plane there, as a fan. It contains that piece, so with the
// caps each half is again a closed surface (to the convex hulls of its cross-section's pieces), and a later
// cut of the half meets the cap too: without it, a point where three cuts meet inside the solid would be in
// no part's hull.
void add_cap(const std::vector<Vec3>& on_plane, const Vec3& n, std::vector<Triangle>& below,
             std::vector<Triangle>& above) {
  if (on_plane.size() < 3) return;
  const Vec3 u = n.unitOrthogonal(), v = n.cross(u);
  std::vector<std::pair<Eigen::Vector2d, int>> p(on_plane.size());
  for (std::size_t i = 0; i < on_plane.size(); ++i)
    p[i] = {Eigen::Vector2d(u.dot(on_plane[i]), v.dot(on_plane[i])), static_cast<int>(i)};
  std::sort(p.begin(), p.end(), [](const auto& a, const auto& b) {
    return a.first.x() < b.first.x() || (a.first.x() == b.first.x() && a.first.y() < b.first.y());
  });
  const auto cross = [](const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
  };
  std::vector<int> hull;  // Andrew's monotone chain, indices into p
  for (int pass = 0; pass < 2; ++pass) {
    const std::size_t start = hull.size();
    for (std::size_t k = 0; k < p.size(); ++k) {
      const std::size_t i = pass == 0 ? k : p.size() - 1 - k;
      while (hull.size() >= start + 2 &&
             cross(p[hull[hull.size() - 2]].first, p[hull.back()].first, p[i].first) <= 0.0)
        hull.pop_back();
      hull.push_back(static_cast<int>(i));
    }
    hull.pop_back();
  }
  for (std::size_t k = 1; k + 1 < hull.size(); ++k) {
    const Triangle t = {on_plane[p[hull[0]].second], on_plane[p[hull[k]].second],
                        on_plane[p[hull[k + 1]].second]};
    below.push_back(t);
    above.push_back(t);
  }
}

void split(const std::vector<Triangle>& triangles, const Vec3& n, double d, std::vector<Triangle>& below,
           std::vector<Triangle>& above) {
  below.clear();
  above.clear();
  for (const Triangle& t : triangles) {
    double lo = 1e300, hi = -1e300;
    for (const Vec3& v : t) {
      lo = std::min(lo, n.dot(v) - d);
      hi = std::max(hi, n.dot(v) - d);
    }
    if (hi <= 0.0) {
      below.push_back(t);
    } else if (lo >= 0.0) {
      above.push_back(t);
    } else {
      clip(t, n, d, 1.0, below);
      clip(t, n, d, -1.0, above);
    }
  }
  // The cross-section's points (the lower half's cut points and vertices on the plane), grouped
  // into its connected pieces: the points of one clipped triangle are joined, and so are points
  // that coincide (the same edge cut from its two triangles, to rounding). Each piece gets its own
  // cap, so a cut across two prongs does not bridge the gap between them.
  std::vector<Vec3> on_plane;
  std::vector<int> group;
  for (const Triangle& t : below) {
    const int first = static_cast<int>(on_plane.size());
    for (const Vec3& v : t) {
      if (std::abs(n.dot(v) - d) > 1e-12 * (1.0 + std::abs(d))) continue;
      on_plane.push_back(v);
      group.push_back(first);  // joined with the triangle's first point on the plane
    }
  }
  if (on_plane.size() < 3 || above.empty()) return;
  const auto root = [&](int i) {
    while (group[i] != i) i = group[i] = group[group[i]];
    return i;
  };
  const double weld = 1e-9 * (1.0 + on_plane[0].norm());
  for (std::size_t i = 0; i < on_plane.size(); ++i) {
    for (std::size_t j = i + 1; j < on_plane.size(); ++j) {
      if ((on_plane[i] - on_plane[j]).squaredNorm() > weld * weld) continue;
      const int a = root(static_cast<int>(i)), b = root(static_cast<int>(j));
      if (a != b) group[std::max(a, b)] = std::min(a, b);
    }
  }
  std::map<int, std::vector<Vec3>> pieces;
  for (std::size_t i = 0; i < on_plane.size(); ++i) pieces[root(static_cast<int>(i))].push_back(on_plane[i]);
  for (const auto& [r, points] : pieces) add_cap(corners_of(points), n, below, above);
}

// Cutting-plane normals: the principal axes of a point set (its covariance's eigenvectors), and
// the mesh frame's axes where they differ from those (a part's features are often aligned with
// the frame it was modelled in).
std::vector<Vec3> cut_axes(const std::vector<Vec3>& points) {
  Vec3 mean = Vec3::Zero();
  for (const Vec3& p : points) mean += p;
  mean /= static_cast<double>(points.size());
  Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
  for (const Vec3& p : points) C += (p - mean) * (p - mean).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(C);
  std::vector<Vec3> axes = {eig.eigenvectors().col(2), eig.eigenvectors().col(1), eig.eigenvectors().col(0)};
  for (int c = 0; c < 3; ++c) {
    const Vec3 e = Vec3::Unit(c);
    if (std::none_of(axes.begin(), axes.begin() + 3,
                     [&](const Vec3& a) { return std::abs(a.dot(e)) > 0.999; }))
      axes.push_back(e);
  }
  return axes;
}

// Where to cut across axis n: at seven even steps of the extent [lo, hi], and through the part's
// vertices (a polyhedron's concave edges are at vertices, so the cut that separates two convex
// pieces exactly passes through some), at most 12 of those spread by rank.
std::vector<double> cut_offsets(const std::vector<Vec3>& points, const Vec3& n, double lo, double hi) {
  const double tol = 1e-6 * std::max(hi - lo, 1e-12);
  std::vector<double> at;
  at.reserve(points.size());
  for (const Vec3& p : points) {
    const double x = n.dot(p);
    if (x > lo + tol && x < hi - tol) at.push_back(x);
  }
  std::sort(at.begin(), at.end());
  at.erase(std::unique(at.begin(), at.end(), [&](double a, double b) { return b - a <= tol; }), at.end());
  constexpr std::size_t kMostThroughVertices = 12;
  std::vector<double> out;
  if (at.size() > kMostThroughVertices) {
    for (std::size_t k = 0; k < kMostThroughVertices; ++k)
      out.push_back(at[(2 * k + 1) * at.size() / (2 * kMostThroughVertices)]);
  } else {
    out = at;
  }
  for (int j = 1; j <= 7; ++j) out.push_back(lo + (hi - lo) * j / 8.0);
  return out;
}

}  // namespace

ConvexDecomposition decompose_convex(const MeshPoints& mesh, int max_parts, double concavity,
                                     const std::string& what) {
  ConvexDecomposition out;
  Vec3 centre;
  out.hull_volume = convex_hull(mesh.points, what, centre).volume;  // throws for a flat mesh
  out.parts_volume = out.hull_volume;

  // Closed: every undirected edge in exactly two triangles, vertices welded by position (to a
  // millionth of the mesh size: files repeat a vertex per triangle, as STL does, and round it).
  Vec3 lo = Vec3::Constant(1e300), hi = Vec3::Constant(-1e300);
  for (const Vec3& p : mesh.points) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const double weld = 1e-6 * std::max((hi - lo).maxCoeff(), 1e-12);
  std::map<std::array<long long, 3>, int> ids;
  std::vector<int> id(mesh.points.size());
  for (std::size_t i = 0; i < mesh.points.size(); ++i) {
    std::array<long long, 3> key;
    for (int c = 0; c < 3; ++c) key[c] = std::llround((mesh.points[i][c] - lo[c]) / weld);
    id[i] = ids.emplace(key, static_cast<int>(ids.size())).first->second;
  }
  std::map<std::pair<int, int>, int> edges;
  double volume6 = 0.0;
  for (const auto& f : mesh.faces) {
    const int a = id[f[0]], b = id[f[1]], c = id[f[2]];
    if (a == b || b == c || c == a) continue;  // a degenerate triangle bounds nothing
    for (const auto& [u, v] : {std::pair{a, b}, std::pair{b, c}, std::pair{c, a}})
      ++edges[{std::min(u, v), std::max(u, v)}];
    volume6 += mesh.points[f[0]].dot(mesh.points[f[1]].cross(mesh.points[f[2]]));
  }
  out.closed =
      !edges.empty() && std::all_of(edges.begin(), edges.end(), [](const auto& e) { return e.second == 2; });
  if (out.closed) out.mesh_volume = std::abs(volume6) / 6.0;

  // Only a closed mesh is split: the parts' hulls contain the solid it bounds. An open surface
  // has no inside to keep, and its one hull is the conservative choice.
  const bool search = max_parts > 1 && out.closed && out.mesh_volume < (1.0 - concavity) * out.hull_volume;
  if (!search) {
    out.parts.push_back(mesh.points);
    return out;
  }

  std::vector<Part> parts(1);
  for (const auto& f : mesh.faces)
    parts[0].triangles.push_back({mesh.points[f[0]], mesh.points[f[1]], mesh.points[f[2]]});
  parts[0].points = corners(parts[0].triangles);
  parts[0].hull_volume = out.hull_volume;
  std::vector<Triangle> below, above, best_below, best_above;
  while (static_cast<int>(parts.size()) < max_parts) {
    // The open part with the largest hull (the most there is to gain).
    int k = -1;
    for (int i = 0; i < static_cast<int>(parts.size()); ++i) {
      if (!parts[i].final && (k < 0 || parts[i].hull_volume > parts[k].hull_volume)) k = i;
    }
    if (k < 0) break;
    Part& part = parts[k];
    if (convex(part)) {
      part.final = true;
      continue;
    }
    double best = part.hull_volume;
    double best_vb = 0.0, best_va = 0.0;
    for (const Vec3& n : cut_axes(part.points)) {
      double from = 1e300, to = -1e300;  // the part's extent along n
      for (const Vec3& p : part.points) {
        from = std::min(from, n.dot(p));
        to = std::max(to, n.dot(p));
      }
      for (const double d : cut_offsets(part.points, n, from, to)) {
        split(part.triangles, n, d, below, above);
        if (below.empty() || above.empty()) continue;
        const double vb = hull_volume(corners(below));
        const double va = hull_volume(corners(above));
        if (vb < 0.0 || va < 0.0) continue;
        if (vb + va < best) {
          best = vb + va;
          best_vb = vb;
          best_va = va;
          std::swap(best_below, below);
          std::swap(best_above, above);
        }
      }
    }
    if (best > (1.0 - concavity) * part.hull_volume) {
      part.final = true;
      continue;
    }
    Part a, b;
    a.triangles = std::move(best_below);
    a.points = corners(a.triangles);
    a.hull_volume = best_vb;
    b.triangles = std::move(best_above);
    b.points = corners(b.triangles);
    b.hull_volume = best_va;
    best_below.clear();
    best_above.clear();
    parts[k] = std::move(a);
    parts.push_back(std::move(b));
  }
  out.parts_volume = 0.0;
  for (Part& p : parts) {
    out.parts_volume += p.hull_volume;
    out.parts.push_back(std::move(p.points));
  }
  return out;
}

}  // namespace nullspace
