// Mesh collision geometry: a mesh file's points (assimp), their convex hull (incremental, with
// every input point inside it) and a conservative sphere cover of the hull.
//
// A URDF <mesh> collision element becomes one CollisionShape of type Hull: the convex hull of
// the mesh's vertices (after its `scale`), exact for the convex meshes robot descriptions ship
// as collision geometry and a conservative cover of any other. The hull carries a cover by at
// most `budget` spheres that contains every point of the hull (not only its vertices): the
// hull is cut by a grid of cells aligned with its principal axes, and each non-empty cell's
// part of the hull (a convex polytope) gets the ball around that polytope's vertices. The fast
// paths (voxel distance fields, culling) use the spheres; distances that are reported use the
// hull itself (world/shape_distance.hpp).
#pragma once

#include <Eigen/Core>
#include <array>
#include <limits>
#include <string>
#include <vector>

namespace nullspace {

/// A convex polytope in its own frame (the frame of the CollisionShape that holds it). The
/// frame's origin is the centre of the hull's bounding box, so `radius` is small.
struct ConvexHull {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<std::array<int, 2>> edges;  // vertex index pairs, each undirected edge once
  /// The vertex graph of the faces' vertices (the first `graph_vertices` vertices): neighbours
  /// of each, for the hill-climbing support search; vertices after them (input points that the
  /// hull's tolerance left outside) are scanned one by one.
  std::vector<std::vector<int>> neighbours;
  int graph_vertices = 0;
  std::vector<Eigen::Vector3d> normals;  // faces: unit outward normal n and offset d,
  std::vector<double> offsets;           //   the hull is { x : n·x <= d for every face }
  std::vector<std::vector<int>>
      faces;            // each face's vertex loop (triangles), counter-clockwise seen from outside
  double radius = 0.0;  // max |vertex|
  double volume = 0.0;  // m³
  /// How far the hull algorithm's tolerance (1e-7 of the mesh size, about the precision of the
  /// single-precision coordinates mesh files hold) left input points outside the hull of its
  /// faces (those more than 1e-9 of the mesh size outside are vertices too; the face offsets
  /// and the cover reach this much farther), m.
  double outside = 0.0;
  /// The cover: centre (hull frame) and radius of each sphere.
  std::vector<Eigen::Vector4d> spheres;
  /// How far the cover reaches beyond the hull: the largest distance from the hull of the
  /// spheres' surface points, sampled on 256 directions per sphere, m.
  double cover_excess = 0.0;
  /// Where the hull came from, for messages and `inspect`.
  std::string source;
  int mesh_vertices = 0, mesh_triangles = 0;
  /// A concave mesh is covered by several hulls (models/convex_decomposition.hpp): this one is
  /// part `part` (from 0) of `parts`.
  int part = 0, parts = 1;

  /// Largest violation of the face inequalities at p (negative inside: minus the distance to
  /// the nearest face plane, which inside a convex polytope is the distance to its surface).
  double plane_distance(const Eigen::Vector3d& p, int* face = nullptr) const;
  /// The vertex farthest along direction u (hull frame): a hill climb on the vertex graph (a
  /// linear function has no local maximum on a convex polytope's graph), then the extra vertices.
  const Eigen::Vector3d& support(const Eigen::Vector3d& u) const {
    int start = 0;
    return support(u, start);
  }
  /// The same, the climb starting at vertex `start` and leaving there the graph vertex it ends at
  /// (the one returned unless an extra vertex beyond the graph wins): a
  /// caller whose directions change little from one query to the next (GJK's iterations, one
  /// simulation step to the next) keeps `start` and climbs a step or two instead of across the hull.
  const Eigen::Vector3d& support(const Eigen::Vector3d& u, int& start) const;
};

/// Points and triangle count of a mesh file (every mesh of the file, with its node
/// transforms), in metres after multiplying by `scale`. Throws ModelError naming `what`
/// (for example "link 'panda_link3': collision mesh") and the path when the file cannot be read
/// or holds no triangles.
struct MeshPoints {
  std::vector<Eigen::Vector3d> points;
  int triangles = 0;
  std::vector<std::array<int, 3>> faces;  // the triangles, as indices into points
};
MeshPoints load_mesh_points(const std::string& path, const Eigen::Vector3d& scale, const std::string& what);

/// The convex hull of points, re-centred on the centre of its bounding box: returns the hull
/// and sets `centre` (in the points' frame). Throws ModelError naming `what` for fewer than
/// four affinely independent points (a flat or degenerate mesh).
ConvexHull convex_hull(const std::vector<Eigen::Vector3d>& points, const std::string& what,
                       Eigen::Vector3d& centre);

/// The volume of the points' convex hull (to the hull's tolerance), m³; 0 where they span none.
/// Cheaper than convex_hull: no vertex graph, no pass over the input points after the hull.
double convex_hull_volume(const std::vector<Eigen::Vector3d>& points);

/// Fills hull.spheres with a cover of at most `budget` spheres (budget >= 1) that contains the
/// whole hull, and hull.cover_excess; among the grids within the budget, the one whose spheres
/// reach least beyond the hull.
void cover_with_spheres(ConvexHull& hull, int budget);

/// The largest distance from the hull of the surface points of the spheres, sampled on
/// `directions` directions per sphere; returns as soon as it reaches `stop`.
double cover_excess(const ConvexHull& hull, const std::vector<Eigen::Vector4d>& spheres, int directions,
                    double stop = std::numeric_limits<double>::infinity());

}  // namespace nullspace
