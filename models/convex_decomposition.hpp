// Concave collision meshes as several convex hulls. A hull is a poor fit for a concave link (a
// gripper's jaws, a U-shaped bracket): it fills the notch, and every distance into the notch is
// reported as contact. The mesh is split top-down by planes: each round takes the part with the
// largest hull and tries cutting planes across its principal axes and the mesh frame's, at seven
// even offsets and through its vertices;
// the cut that leaves the smallest sum of the two halves' hull volumes is kept if it shrinks the
// part's hull volume by at least `concavity` (a convex part cannot gain: its halves' hulls are its
// own hull cut in two), else the part is final. The triangles are clipped by the plane, the
// points where their edges cross it belong to both halves, and both halves get the cut's caps (the
// 2-D convex hull of each connected piece of the cross-section, as triangles), so each half is again a closed
// surface around its share of the solid: the union of the parts' hulls contains the mesh's solid, however
// deep the cuts nest, and the hulls stay a conservative cover of the link.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "nullspace/models/convex_hull.hpp"

namespace nullspace {

struct ConvexDecomposition {
  /// Each part's points (mesh vertices and cut points), to be hulled; one part: the mesh's points.
  std::vector<std::vector<Eigen::Vector3d>> parts;
  bool closed = false;        // every edge shared by exactly two triangles (vertices welded)
  double mesh_volume = 0.0;   // of the solid a closed mesh bounds, m³ (0 if not closed)
  double hull_volume = 0.0;   // of the mesh's one hull, m³
  double parts_volume = 0.0;  // the sum of the parts' hull volumes, m³
};

/// Splits `mesh` into at most `max_parts` convex parts (see above). Only a closed mesh is split
/// (an open surface has no inside to keep: one hull covers it), and only where its volume is less
/// than 1 − `concavity` of its hull's; a part whose surface is convex is final without a search.
/// Deterministic. Throws ModelError (naming `what`) as convex_hull does when the mesh spans no volume.
ConvexDecomposition decompose_convex(const MeshPoints& mesh, int max_parts, double concavity,
                                     const std::string& what);

}  // namespace nullspace
