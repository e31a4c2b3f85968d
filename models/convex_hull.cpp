#include "nullspace/models/convex_hull.hpp"

#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <fmt/format.h>

#include <tinyxml.h>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <assimp/Importer.hpp>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <sstream>
#include <string_view>
#include <utility>
#include <vector>

#include "nullspace/models/error.hpp"
#include "nullspace/models/file_bytes.hpp"

namespace nullspace {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

using Vec3 = Eigen::Vector3d;

// Every mesh under the root with the transforms of its nodes (iteratively: a file may nest nodes
// deeper than the stack would allow). Indices are checked, not trusted: a corrupted file must not
// make us read past an array.
void collect(const aiScene& scene, const aiNode& root, const Vec3& scale, const std::string& what,
             const std::string& path, MeshPoints& out) {
  auto corrupt = [&](const std::string& detail) {
    return ModelError(fmt::format("{} '{}' is corrupted: {} (expected a consistent STL, COLLADA or OBJ mesh)",
                                  what, path, detail));
  };
  std::vector<std::pair<const aiNode*, aiMatrix4x4>> stack{{&root, root.mTransformation}};
  while (!stack.empty()) {
    const auto [node, X] = stack.back();
    stack.pop_back();
    for (unsigned m = 0; m < node->mNumMeshes; ++m) {
      if (node->mMeshes[m] >= scene.mNumMeshes) throw corrupt("a node names a mesh the file does not have");
      const aiMesh& mesh = *scene.mMeshes[node->mMeshes[m]];
      const int first = static_cast<int>(out.points.size());
      for (unsigned v = 0; v < mesh.mNumVertices; ++v) {
        const aiVector3D p = X * mesh.mVertices[v];
        const Vec3 q(scale.x() * p.x, scale.y() * p.y, scale.z() * p.z);
        if (!q.allFinite()) throw corrupt(fmt::format("vertex {} is not a finite point", v));
        out.points.push_back(q);
      }
      for (unsigned f = 0; f < mesh.mNumFaces; ++f) {
        const aiFace& face = mesh.mFaces[f];
        if (face.mNumIndices != 3) continue;
        for (unsigned k = 0; k < 3; ++k) {
          if (face.mIndices[k] >= mesh.mNumVertices)
            throw corrupt(fmt::format("face {} names a vertex it does not have", f));
        }
        ++out.triangles;
        out.faces.push_back({first + static_cast<int>(face.mIndices[0]),
                             first + static_cast<int>(face.mIndices[1]),
                             first + static_cast<int>(face.mIndices[2])});
      }
    }
    for (unsigned c = node->mNumChildren; c-- > 0;)  // the first child on top: the file's order
      stack.emplace_back(node->mChildren[c], X * node->mChildren[c]->mTransformation);
  }
}

// Assimp's COLLADA reader trusts the file: a count attribute or a number list it cannot parse
// (one flipped character in an index list) has made it allocate gigabytes for a 1 kB file. So
// the arrays are checked first: every count attribute at most the file's size in bytes (each
// counted item needs one), every float_array a list of numbers of its count, every index list
// (p, vcount, v, int_array) a list of whole numbers, and the whole file well-formed XML.
void check_collada_arrays(const std::string& path, const std::string& what) {
  std::string xml = read_file_bytes(path).value_or("");
  if (xml.empty()) return;  // unreadable or empty: Assimp's message says so
  if (xml.compare(0, 3, "\xEF\xBB\xBF") == 0) xml.erase(0, 3);  // a UTF-8 byte order mark
  TiXmlDocument doc;
  // Byte by byte (TinyXML's legacy encoding): its UTF-8 mode reads past the end of a character
  // cut short there; the arrays checked are ASCII either way.
  doc.Parse(xml.c_str(), nullptr, TIXML_ENCODING_LEGACY);
  if (doc.Error()) {  // Assimp's own reader is more lenient, and then trusts what it half read
    throw ModelError(
        fmt::format("{} '{}':{}:{}: malformed XML: {} (expected a COLLADA file: an XML document)", what, path,
                    doc.ErrorRow(), doc.ErrorCol(), doc.ErrorDesc()));
  }
  auto fail = [&](const TiXmlElement* e, const std::string& detail) {
    throw ModelError(
        fmt::format("{} '{}':{}:{}: <{}>: {} (expected a COLLADA file whose arrays hold the numbers "
                    "they declare)",
                    what, path, e->Row(), e->Column(), e->Value(), detail));
  };
  std::vector<const TiXmlElement*> stack;
  if (doc.RootElement() != nullptr) stack.push_back(doc.RootElement());
  while (!stack.empty()) {
    const TiXmlElement* e = stack.back();
    stack.pop_back();
    const std::string name = e->Value();
    std::size_t count = 0;
    const bool counted = e->Attribute("count") != nullptr;
    for (const char* attr : {"count", "stride"}) {
      const char* v = e->Attribute(attr);
      if (v == nullptr) continue;
      char* end = nullptr;
      errno = 0;
      const unsigned long long n = std::strtoull(v, &end, 10);
      if (end == v || *end != '\0' || errno != 0 || v[0] == '-' || n > xml.size())
        fail(e, fmt::format("{}=\"{}\" (at most {}, the file's size in bytes)", attr, v, xml.size()));
      if (std::string_view(attr) == "count") count = static_cast<std::size_t>(n);
    }
    const bool reals = name == "float_array";
    const bool whole = name == "p" || name == "vcount" || name == "v" || name == "int_array";
    if (reals || whole) {
      const char* body = e->GetText();
      std::istringstream tokens(body != nullptr ? body : "");
      std::string token;
      std::size_t n = 0;
      while (tokens >> token) {
        char* end = nullptr;
        if (reals) {
          std::strtod(token.c_str(), &end);
        } else {
          std::strtoll(token.c_str(), &end, 10);
        }
        if (end == token.c_str() || *end != '\0')
          fail(e, fmt::format("'{}' is not a {}", token.substr(0, 20), reals ? "number" : "whole number"));
        ++n;
      }
      if (reals && counted && n != count) fail(e, fmt::format("count=\"{}\" but {} numbers", count, n));
    }
    for (const TiXmlElement* c = e->FirstChildElement(); c != nullptr; c = c->NextSiblingElement())
      stack.push_back(c);
  }
}

bool has_extension(const std::string& path, std::string_view ext) {
  if (path.size() < ext.size()) return false;
  for (std::size_t i = 0; i < ext.size(); ++i) {
    if (std::tolower(static_cast<unsigned char>(path[path.size() - ext.size() + i])) != ext[i]) return false;
  }
  return true;
}

// The part of [a, b] inside { x : n_k·x <= d_k for all k } as parameters [t0, t1]; false if empty.
template <typename Normals, typename Offsets>
bool clip_segment(const Vec3& a, const Vec3& b, const Normals& n, const Offsets& d, std::size_t count,
                  double& t0, double& t1) {
  t0 = 0.0;
  t1 = 1.0;
  const Vec3 ab = b - a;
  for (std::size_t k = 0; k < count; ++k) {
    const double num = d[k] - n[k].dot(a);  // >= 0 where a satisfies the constraint
    const double den = n[k].dot(ab);
    if (std::abs(den) < 1e-15) {
      if (num < 0.0) return false;
      continue;
    }
    const double t = num / den;
    if (den > 0.0) {
      t1 = std::min(t1, t);
    } else {
      t0 = std::max(t0, t);
    }
    if (t0 > t1) return false;
  }
  return true;
}

// The vertices of hull ∩ cell (an axis-aligned box [lo, hi] in the frame given by the rows of
// R): every vertex of the intersection of two convex polytopes lies on an edge of one of them,
// inside the other, and is an end of that edge's clipped part.
void cell_polytope(const ConvexHull& hull, const std::vector<Vec3>& local, const Eigen::Matrix3d& R,
                   const Vec3& lo, const Vec3& hi, std::vector<Vec3>& out) {
  out.clear();
  std::array<Vec3, 6> bn;
  std::array<double, 6> bd;
  for (int k = 0; k < 3; ++k) {
    bn[2 * k] = Vec3::Unit(k);
    bd[2 * k] = hi[k];
    bn[2 * k + 1] = -Vec3::Unit(k);
    bd[2 * k + 1] = -lo[k];
  }
  double t0 = 0.0, t1 = 0.0;
  for (const auto& e : hull.edges) {
    const Vec3& a = local[e[0]];
    const Vec3& b = local[e[1]];
    if (!clip_segment(a, b, bn, bd, 6, t0, t1)) continue;
    out.push_back(a + t0 * (b - a));
    out.push_back(a + t1 * (b - a));
  }
  // The hull's faces in the cell frame.
  static thread_local std::vector<Vec3> hn;
  static thread_local std::vector<double> hd;
  hn.resize(hull.normals.size());
  hd.resize(hull.normals.size());
  for (std::size_t f = 0; f < hull.normals.size(); ++f) {
    hn[f] = R * hull.normals[f];
    hd[f] = hull.offsets[f];
  }
  for (int i = 0; i < 8; ++i) {
    for (int k = 0; k < 3; ++k) {
      if (i & (1 << k)) continue;
      const Vec3 a((i & 1) ? hi.x() : lo.x(), (i & 2) ? hi.y() : lo.y(), (i & 4) ? hi.z() : lo.z());
      Vec3 b = a;
      b[k] = hi[k];
      if (!clip_segment(a, b, hn, hd, hn.size(), t0, t1)) continue;
      out.push_back(a + t0 * (b - a));
      out.push_back(a + t1 * (b - a));
    }
  }
}

// A ball containing the points: Bădoiu–Clarkson iterations from the box centre, then the
// radius that reaches the farthest point from the final centre.
Eigen::Vector4d enclosing_ball(const std::vector<Vec3>& p) {
  Vec3 lo = Vec3::Constant(kInf), hi = Vec3::Constant(-kInf);
  for (const Vec3& x : p) {
    lo = lo.cwiseMin(x);
    hi = hi.cwiseMax(x);
  }
  Vec3 c = 0.5 * (lo + hi);
  auto farthest = [&](const Vec3& centre, double& r2) {
    std::size_t best = 0;
    r2 = -1.0;
    for (std::size_t i = 0; i < p.size(); ++i) {
      const double d2 = (p[i] - centre).squaredNorm();
      if (d2 > r2) {
        r2 = d2;
        best = i;
      }
    }
    return best;
  };
  double r2 = 0.0;
  Vec3 best_c = c;
  farthest(c, r2);
  double best_r2 = r2;
  for (int it = 1; it <= 64; ++it) {
    const std::size_t f = farthest(c, r2);
    if (r2 < best_r2) {
      best_r2 = r2;
      best_c = c;
    }
    c += (p[f] - c) / (it + 1.0);
  }
  farthest(c, r2);
  if (r2 < best_r2) {
    best_r2 = r2;
    best_c = c;
  }
  // The radius is the farthest distance from the chosen centre, rounded up a little so that
  // floating-point noise never puts a vertex outside.
  return Eigen::Vector4d(best_c.x(), best_c.y(), best_c.z(), std::sqrt(best_r2) * (1.0 + 1e-12) + 1e-12);
}

// Distance from p (outside) to the polytope whose faces are hull.faces over the first `count`
// vertices with the given offsets: the smallest distance to a face polygon.
double boundary_distance(const ConvexHull& hull, const std::vector<double>& offsets, std::size_t count,
                         const Vec3& p) {
  double best = kInf;
  for (std::size_t f = 0; f < hull.faces.size(); ++f) {
    const std::vector<int>& loop = hull.faces[f];
    const Vec3& n = hull.normals[f];
    const Vec3 q = p - (n.dot(p) - offsets[f]) * n;  // projection on the face plane
    bool inside = true;
    double edge = kInf;
    for (std::size_t i = 0; i < loop.size(); ++i) {
      if (static_cast<std::size_t>(loop[i]) >= count) continue;
      const Vec3& a = hull.vertices[loop[i]];
      const Vec3& b = hull.vertices[loop[(i + 1) % loop.size()]];
      if ((b - a).cross(q - a).dot(n) < 0.0) inside = false;  // the loop turns counter-clockwise about n
      const Vec3 ab = b - a;
      const double t = std::clamp((p - a).dot(ab) / std::max(ab.squaredNorm(), 1e-30), 0.0, 1.0);
      edge = std::min(edge, (p - (a + t * ab)).norm());
    }
    best = std::min(best, inside ? (p - q).norm() : edge);
  }
  return best;
}

}  // namespace

double ConvexHull::plane_distance(const Eigen::Vector3d& p, int* face) const {
  double best = -kInf;
  for (std::size_t f = 0; f < normals.size(); ++f) {
    const double s = normals[f].dot(p) - offsets[f];
    if (s > best) {
      best = s;
      if (face) *face = static_cast<int>(f);
    }
  }
  return best;
}

const Eigen::Vector3d& ConvexHull::support(const Eigen::Vector3d& u, int& start) const {
  int at = start >= 0 && start < graph_vertices ? start : 0;
  double best = vertices[at].dot(u);
  for (bool moved = true; moved;) {
    moved = false;
    for (const int n : neighbours[at]) {
      const double h = vertices[n].dot(u);
      if (h > best) {
        best = h;
        at = n;
        moved = true;
      }
    }
  }
  for (std::size_t i = graph_vertices; i < vertices.size(); ++i) {
    const double h = vertices[i].dot(u);
    if (h > best) {
      best = h;
      at = static_cast<int>(i);
    }
  }
  if (at < graph_vertices) start = at;
  return vertices[at];
}

MeshPoints load_mesh_points(const std::string& path, const Eigen::Vector3d& scale, const std::string& what) {
  Assimp::Importer importer;
  // Collada files declare their up axis; robot descriptions mean the file's own axes (what
  // RViz and the URDF convention show), so the up-axis rotation is not applied.
  importer.SetPropertyBool(AI_CONFIG_IMPORT_COLLADA_IGNORE_UP_DIRECTION, true);
  if (has_extension(path, ".dae")) check_collada_arrays(path, what);
  // ValidateDataStructure: Assimp's own check of the scene it read (indices in range and the like).
  const aiScene* scene = importer.ReadFile(
      path, aiProcess_Triangulate | aiProcess_JoinIdenticalVertices | aiProcess_ValidateDataStructure);
  if (scene == nullptr || scene->mRootNode == nullptr) {
    throw ModelError(fmt::format("{} '{}' cannot be read: {} (expected an STL, COLLADA or OBJ mesh)", what,
                                 path, importer.GetErrorString()));
  }
  MeshPoints out;
  collect(*scene, *scene->mRootNode, scale, what, path, out);
  if (out.triangles == 0) {
    throw ModelError(fmt::format("{} '{}' has no triangles (expected a surface mesh)", what, path));
  }
  return out;
}

namespace {

// The hull; `tight`: also the pass that makes every input point a vertex or a point inside (see
// below), which a volume alone does not need.
ConvexHull build_hull(const std::vector<Eigen::Vector3d>& points, const std::string& what,
                      Eigen::Vector3d& centre, bool tight) {
  auto degenerate = [&]() {
    return ModelError(fmt::format(
        "{}: its points span no volume (a flat or degenerate mesh; expected a closed 3-D shape)", what));
  };
  if (points.size() < 4) throw degenerate();
  Vec3 lo = Vec3::Constant(kInf), hi = Vec3::Constant(-kInf);
  for (const Vec3& p : points) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  centre = 0.5 * (lo + hi);
  std::vector<Vec3> pts(points.size());
  for (std::size_t i = 0; i < pts.size(); ++i) pts[i] = points[i] - centre;
  const double scale = std::max((hi - lo).maxCoeff(), 1e-12);
  // A point counts as outside a face only beyond eps; the points this leaves outside are taken
  // care of after the hull is built (see below).
  const double eps = 1e-7 * scale;

  // Incremental hull of triangles: start from a tetrahedron of extreme points, then add each
  // point outside the current hull by replacing the faces it sees with a fan from their horizon.
  struct Face {
    std::array<int, 3> v;
    Vec3 n;
    double d;
  };
  auto farthest = [&](auto&& measure) {
    std::size_t best = 0;
    double m = -1.0;
    for (std::size_t i = 0; i < pts.size(); ++i) {
      const double x = measure(pts[i]);
      if (x > m) {
        m = x;
        best = i;
      }
    }
    return std::make_pair(static_cast<int>(best), m);
  };
  const int i0 = farthest([&](const Vec3& p) { return -p.x(); }).first;
  const auto [i1, d1] = farthest([&](const Vec3& p) { return (p - pts[i0]).norm(); });
  const Vec3 axis = (pts[i1] - pts[i0]).normalized();
  const auto [i2, d2] = farthest([&](const Vec3& p) { return (p - pts[i0]).cross(axis).norm(); });
  const Vec3 plane = (pts[i1] - pts[i0]).cross(pts[i2] - pts[i0]).normalized();
  const auto [i3, d3] = farthest([&](const Vec3& p) { return std::abs((p - pts[i0]).dot(plane)); });
  if (d1 < 1e3 * eps || d2 < 1e3 * eps || d3 < 1e3 * eps) throw degenerate();
  const Vec3 inner = 0.25 * (pts[i0] + pts[i1] + pts[i2] + pts[i3]);
  std::vector<Face> faces;
  auto add_face = [&](int a, int b, int c, const Vec3& fallback) {
    Vec3 n = (pts[b] - pts[a]).cross(pts[c] - pts[a]);
    const double len = n.norm();
    n = len > 1e-300 ? Vec3(n / len) : fallback;
    faces.push_back({{a, b, c}, n, n.dot(pts[a])});
  };
  auto outward = [&](int a, int b, int c) {  // orient (a, b, c) away from the inner point
    const Vec3 n = (pts[b] - pts[a]).cross(pts[c] - pts[a]);
    if (n.dot(pts[a] - inner) < 0.0) std::swap(b, c);
    add_face(a, b, c, Vec3::UnitZ());
  };
  outward(i0, i1, i2);
  outward(i0, i1, i3);
  outward(i0, i2, i3);
  outward(i1, i2, i3);
  std::vector<char> visible;
  std::vector<std::pair<int, int>> edges, sorted_edges;
  for (int p = 0; p < static_cast<int>(pts.size()); ++p) {
    visible.assign(faces.size(), 0);
    bool any = false;
    for (std::size_t f = 0; f < faces.size(); ++f) {
      if (faces[f].n.dot(pts[p]) - faces[f].d > eps) visible[f] = any = true;
    }
    if (!any) continue;
    // The horizon: directed edges of visible faces whose reverse is not on a visible face.
    edges.clear();
    Vec3 seen = Vec3::Zero();
    for (std::size_t f = 0; f < faces.size(); ++f) {
      if (!visible[f]) continue;
      seen += faces[f].n;
      for (int k = 0; k < 3; ++k) edges.emplace_back(faces[f].v[k], faces[f].v[(k + 1) % 3]);
    }
    std::vector<Face> kept;
    kept.reserve(faces.size());
    for (std::size_t f = 0; f < faces.size(); ++f) {
      if (!visible[f]) kept.push_back(faces[f]);
    }
    faces.swap(kept);
    const Vec3 fallback = seen.normalized();
    sorted_edges.assign(edges.begin(), edges.end());
    std::sort(sorted_edges.begin(), sorted_edges.end());
    for (const auto& [a, b] : edges) {
      if (!std::binary_search(sorted_edges.begin(), sorted_edges.end(), std::make_pair(b, a)))
        add_face(a, b, p, fallback);
    }
  }

  // Vertices (renumbered), edges (each undirected edge once) and faces.
  ConvexHull hull;
  std::vector<int> index(pts.size(), -1);
  for (const Face& f : faces) {
    std::vector<int> loop;
    for (int k = 0; k < 3; ++k) {
      int& i = index[f.v[k]];
      if (i < 0) {
        i = static_cast<int>(hull.vertices.size());
        hull.vertices.push_back(pts[f.v[k]]);
      }
      loop.push_back(i);
    }
    for (int k = 0; k < 3; ++k) {
      const int a = loop[k], b = loop[(k + 1) % 3];
      if (a < b) hull.edges.push_back({a, b});  // its twin on the neighbouring face has a > b
    }
    hull.normals.push_back(f.n);
    hull.offsets.push_back(f.d);
    hull.faces.push_back(loop);
    const Vec3 c = (pts[f.v[0]] + pts[f.v[1]] + pts[f.v[2]]) / 3.0;
    const double area = 0.5 * (pts[f.v[1]] - pts[f.v[0]]).cross(pts[f.v[2]] - pts[f.v[0]]).norm();
    hull.volume += area * f.n.dot(c - inner) / 3.0;
  }
  for (const Vec3& v : hull.vertices) hull.radius = std::max(hull.radius, v.norm());
  if (hull.volume < 1e-15) throw degenerate();
  hull.graph_vertices = static_cast<int>(hull.vertices.size());
  if (!tight) return hull;
  hull.neighbours.assign(hull.vertices.size(), {});
  for (const auto& e : hull.edges) {
    hull.neighbours[e[0]].push_back(e[1]);
    hull.neighbours[e[1]].push_back(e[0]);
  }
  // A point within eps outside a face was taken as inside. Such points become vertices too (the
  // support function then spans every input point), the face offsets rise to contain them, and
  // `outside` records how far outside they were, which the sphere cover adds to its radii.
  // Violations below `round` (rounding of the plane equations at the face's own vertices) only
  // raise the offsets.
  const double round = 1e-12 * scale;
  hull.outside = round;
  const std::size_t own = hull.vertices.size();
  const std::vector<double> offsets = hull.offsets;
  for (const Vec3& p : pts) {
    bool out = false;
    for (std::size_t f = 0; f < hull.normals.size(); ++f) {
      const double h = hull.normals[f].dot(p);
      if (h > offsets[f]) {
        out = out || h > offsets[f] + round;
        hull.offsets[f] = std::max(hull.offsets[f], h);
      }
    }
    if (!out) continue;
    const double d = boundary_distance(hull, offsets, own, p);
    hull.outside = std::max(hull.outside, d);
    if (d <= 1e-9 * scale) continue;  // on the surface to rounding: not worth a vertex
    hull.vertices.push_back(p);
    hull.radius = std::max(hull.radius, p.norm());
  }
  return hull;
}

}  // namespace

ConvexHull convex_hull(const std::vector<Eigen::Vector3d>& points, const std::string& what,
                       Eigen::Vector3d& centre) {
  return build_hull(points, what, centre, true);
}

double convex_hull_volume(const std::vector<Eigen::Vector3d>& points) {
  try {
    Eigen::Vector3d centre;
    return build_hull(points, "", centre, false).volume;
  } catch (const ModelError&) {
    return 0.0;
  }
}

void cover_with_spheres(ConvexHull& hull, int budget) {
  budget = std::max(budget, 1);
  // Principal axes of the vertices (rows of R map the hull frame into the cell frame).
  Vec3 mean = Vec3::Zero();
  for (const Vec3& v : hull.vertices) mean += v;
  mean /= static_cast<double>(hull.vertices.size());
  Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
  for (const Vec3& v : hull.vertices) C += (v - mean) * (v - mean).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(C);
  const Eigen::Matrix3d R = eig.eigenvectors().transpose();
  std::vector<Vec3> local(hull.vertices.size());
  Vec3 lo = Vec3::Constant(kInf), hi = Vec3::Constant(-kInf);
  for (std::size_t i = 0; i < local.size(); ++i) {
    local[i] = R * hull.vertices[i];
    lo = lo.cwiseMin(local[i]);
    hi = hi.cwiseMax(local[i]);
  }
  const Vec3 extent = (hi - lo).cwiseMax(1e-9);
  std::vector<Eigen::Vector4d> best;
  double best_excess = kInf;
  std::vector<Vec3> points;
  std::vector<Eigen::Vector4d> spheres;
  // Grids of nx × ny × nz cells along the principal axes; each non-empty cell's part of the hull
  // gets its ball. Among the grids within the budget, the one whose spheres reach least beyond
  // the hull.
  const int max_cells = 3 * budget;
  for (int nx = 1; nx <= max_cells; ++nx) {
    for (int ny = 1; nx * ny <= max_cells; ++ny) {
      for (int nz = 1; nx * ny * nz <= max_cells; ++nz) {
        const Vec3 step = extent.cwiseQuotient(Vec3(nx, ny, nz));
        if (step.maxCoeff() > 3.0 * step.minCoeff() && step.minCoeff() < extent.minCoeff())
          continue;  // slivers
        spheres.clear();
        for (int i = 0; i < nx && static_cast<int>(spheres.size()) <= budget; ++i) {
          for (int j = 0; j < ny; ++j) {
            for (int k = 0; k < nz; ++k) {
              const Vec3 a = lo + step.cwiseProduct(Vec3(i, j, k));
              const Vec3 b = lo + step.cwiseProduct(Vec3(i + 1, j + 1, k + 1));
              cell_polytope(hull, local, R, a, b, points);
              if (points.empty()) continue;
              const Eigen::Vector4d ball = enclosing_ball(points);
              const Vec3 c = R.transpose() * ball.head<3>();
              spheres.emplace_back(c.x(), c.y(), c.z(), ball[3] + hull.outside);
            }
          }
        }
        if (static_cast<int>(spheres.size()) > budget) continue;
        const double excess = cover_excess(hull, spheres, 24, best_excess);
        if (excess < best_excess * (1.0 - 1e-9) || (excess <= best_excess && spheres.size() < best.size())) {
          best_excess = excess;
          best = spheres;
        }
      }
    }
  }
  hull.spheres = best;
  hull.cover_excess = cover_excess(hull, best, 256);
}

double cover_excess(const ConvexHull& hull, const std::vector<Eigen::Vector4d>& spheres, int directions,
                    double stop) {
  // Directions spread evenly over the sphere (a Fibonacci lattice).
  const double golden = M_PI * (3.0 - std::sqrt(5.0));
  double worst = 0.0;
  for (const Eigen::Vector4d& ball : spheres) {
    for (int k = 0; k < directions; ++k) {
      const double z = 1.0 - 2.0 * (k + 0.5) / directions, rho = std::sqrt(std::max(0.0, 1.0 - z * z));
      const Vec3 p =
          ball.head<3>() + ball[3] * Vec3(rho * std::cos(golden * k), rho * std::sin(golden * k), z);
      if (hull.plane_distance(p) <= worst) continue;  // a lower bound on its distance: not the worst
      worst = std::max(worst, boundary_distance(hull, hull.offsets, hull.vertices.size(), p));
      if (worst >= stop) return worst;
    }
  }
  return worst;
}

}  // namespace nullspace
