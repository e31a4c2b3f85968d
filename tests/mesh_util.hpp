// Meshes the tests write themselves: triangle soups of a box, a cylinder and a sphere, saved as
// ASCII STL, so that mesh collision geometry can be compared with the primitive it stands for.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <fstream>
#include <string>
#include <vector>

namespace nullspace::test {

using Triangle = std::array<Eigen::Vector3d, 3>;

inline void write_stl(const std::string& path, const std::vector<Triangle>& triangles) {
  std::ofstream out(path);
  out << "solid test\n";
  for (const Triangle& t : triangles) {
    const Eigen::Vector3d n = (t[1] - t[0]).cross(t[2] - t[0]).normalized();
    out << "facet normal " << n.x() << ' ' << n.y() << ' ' << n.z() << "\n outer loop\n";
    for (const auto& v : t) out << "  vertex " << v.x() << ' ' << v.y() << ' ' << v.z() << '\n';
    out << " endloop\nendfacet\n";
  }
  out << "endsolid test\n";
}

/// The box [−h, h], two triangles per face.
inline std::vector<Triangle> box_mesh(const Eigen::Vector3d& h) {
  std::vector<Triangle> out;
  for (int axis = 0; axis < 3; ++axis) {
    for (double side : {-1.0, 1.0}) {
      const int u = (axis + 1) % 3, v = (axis + 2) % 3;
      std::array<Eigen::Vector3d, 4> c;
      for (int k = 0; k < 4; ++k) {
        c[k][axis] = side * h[axis];
        c[k][u] = ((k == 1 || k == 2) ? 1.0 : -1.0) * h[u];
        c[k][v] = (k >= 2 ? 1.0 : -1.0) * h[v];
      }
      out.push_back({c[0], c[1], c[2]});
      out.push_back({c[0], c[2], c[3]});
    }
  }
  return out;
}

/// A prism of n sides whose faces touch the cylinder of radius r (circumscribed: the mesh
/// contains the cylinder and exceeds it by at most r (1/cos(π/n) − 1)), height 2 hz, axis z.
inline std::vector<Triangle> cylinder_mesh(double r, double hz, int n) {
  const double R = r / std::cos(M_PI / n);
  std::vector<Triangle> out;
  for (int k = 0; k < n; ++k) {
    const double a = 2.0 * M_PI * k / n, b = 2.0 * M_PI * (k + 1) / n;
    const Eigen::Vector3d p(R * std::cos(a), R * std::sin(a), 0.0), q(R * std::cos(b), R * std::sin(b), 0.0);
    const Eigen::Vector3d up(0, 0, hz), down(0, 0, -hz);
    out.push_back({p + down, q + down, q + up});
    out.push_back({p + down, q + up, p + up});
    out.push_back({Eigen::Vector3d(down), q + down, p + down});
    out.push_back({Eigen::Vector3d(up), p + up, q + up});
  }
  return out;
}

/// A UV sphere of radius R (vertices on the sphere: inscribed), `rings` × `segments`.
inline std::vector<Triangle> sphere_mesh(double R, int rings, int segments) {
  auto at = [&](int i, int j) {
    const double th = M_PI * i / rings, ph = 2.0 * M_PI * j / segments;
    return Eigen::Vector3d(R * std::sin(th) * std::cos(ph), R * std::sin(th) * std::sin(ph),
                           R * std::cos(th));
  };
  std::vector<Triangle> out;
  for (int i = 0; i < rings; ++i) {
    for (int j = 0; j < segments; ++j) {
      out.push_back({at(i, j), at(i + 1, j), at(i + 1, j + 1)});
      out.push_back({at(i, j), at(i + 1, j + 1), at(i, j + 1)});
    }
  }
  return out;
}

/// A closed U: the polygon (−a,−b) (a,−b) (a,b) (a−t,b) (a−t,−b+t) (−a+t,−b+t) (−a+t,b) (−a,b)
/// in x–y (a bar of thickness t along y = −b and two prongs of width t up to y = b, the notch
/// between them open towards +y), extruded over z in [−hz, hz]; outward normals. Its volume is
/// 2 hz (2at + 4bt − 2t²).
inline std::vector<Triangle> u_mesh(double a, double b, double t, double hz) {
  const std::array<Eigen::Vector2d, 8> p = {Eigen::Vector2d(-a, -b),        Eigen::Vector2d(a, -b),
                                            Eigen::Vector2d(a, b),          Eigen::Vector2d(a - t, b),
                                            Eigen::Vector2d(a - t, -b + t), Eigen::Vector2d(-a + t, -b + t),
                                            Eigen::Vector2d(-a + t, b),     Eigen::Vector2d(-a, b)};
  const auto at = [&](int i, double z) { return Eigen::Vector3d(p[i].x(), p[i].y(), z); };
  std::vector<Triangle> out;
  // The caps: a triangulation of the polygon by its own vertices (counter-clockwise from +z).
  const int caps[6][3] = {{0, 1, 4}, {1, 2, 3}, {1, 3, 4}, {0, 4, 5}, {0, 5, 6}, {0, 6, 7}};
  for (const auto& c : caps) {
    out.push_back({at(c[0], hz), at(c[1], hz), at(c[2], hz)});
    out.push_back({at(c[0], -hz), at(c[2], -hz), at(c[1], -hz)});
  }
  // The walls: the polygon is counter-clockwise, so each edge's outward normal is to its right.
  for (int i = 0; i < 8; ++i) {
    const int j = (i + 1) % 8;
    out.push_back({at(i, -hz), at(j, -hz), at(j, hz)});
    out.push_back({at(i, -hz), at(j, hz), at(i, hz)});
  }
  return out;
}

/// The closed surface of a union of cubes of edge `size` on the grid (cell c spans c·size to
/// (c + 1)·size): two triangles for each cube face whose neighbour is not in the set, outward.
/// The cells must meet face to face (no two touching along an edge or a corner only).
inline std::vector<Triangle> voxel_mesh(const std::vector<std::array<int, 3>>& cells, double size) {
  const auto has = [&](std::array<int, 3> c) {
    for (const auto& d : cells) {
      if (d == c) return true;
    }
    return false;
  };
  std::vector<Triangle> out;
  for (const auto& c : cells) {
    for (int axis = 0; axis < 3; ++axis) {
      for (int side : {-1, 1}) {
        std::array<int, 3> n = c;
        n[axis] += side;
        if (has(n)) continue;
        const int u = (axis + 1) % 3, v = (axis + 2) % 3;
        std::array<Eigen::Vector3d, 4> q;
        for (int k = 0; k < 4; ++k) {
          Eigen::Vector3d p;
          p[axis] = (c[axis] + (side > 0 ? 1 : 0)) * size;
          p[u] = (c[u] + ((k == 1 || k == 2) ? 1 : 0)) * size;
          p[v] = (c[v] + (k >= 2 ? 1 : 0)) * size;
          q[k] = p;
        }
        // (u, v) is right-handed with the axis: counter-clockwise seen from +axis.
        if (side > 0) {
          out.push_back({q[0], q[1], q[2]});
          out.push_back({q[0], q[2], q[3]});
        } else {
          out.push_back({q[0], q[2], q[1]});
          out.push_back({q[0], q[3], q[2]});
        }
      }
    }
  }
  return out;
}

}  // namespace nullspace::test
