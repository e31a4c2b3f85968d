// URDF loading: a validation pass over the XML (for messages that name the element and its
// line), then urdfdom for the model, then the reduction to bodies and frames.
#include <console_bridge/console.h>
#include <fmt/format.h>
#include <tinyxml.h>
#include <urdf_parser/urdf_parser.h>
#include <cstdlib>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <sstream>

#include "nullspace/models/convex_decomposition.hpp"
#include "nullspace/models/error.hpp"
#include "nullspace/models/file_bytes.hpp"
#include "nullspace/models/robot_model.hpp"
#include "nullspace/models/utf8.hpp"

namespace nullspace {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kMinSkeletonSegment = 1e-3;  // m; shorter link skeleton segments are dropped

class XmlChecker {
 public:
  explicit XmlChecker(std::string source) : source_(std::move(source)) {}

  [[noreturn]] void fail(const TiXmlNode* node, const std::string& what) const {
    if (node != nullptr && node->Row() > 0) {
      throw ModelError(fmt::format("{}:{}:{}: {}", source_, node->Row(), node->Column(), what));
    }
    throw ModelError(fmt::format("{}: {}", source_, what));
  }

  std::string required(const TiXmlElement* e, const char* attr, const std::string& owner) const {
    const char* v = e->Attribute(attr);
    if (v == nullptr || *v == '\0') {
      fail(e, fmt::format("{}: <{}> has no '{}' attribute (expected {}=\"...\")", owner, e->Value(), attr,
                          attr));
    }
    return v;
  }

  /// Parses exactly n finite numbers separated by white space.
  std::vector<double> numbers(const TiXmlElement* e, const char* attr, std::size_t n,
                              const std::string& owner, bool required_attr) const {
    const char* v = e->Attribute(attr);
    if (v == nullptr) {
      if (required_attr) {
        fail(e, fmt::format("{}: <{}> has no '{}' attribute (expected {} number{})", owner, e->Value(), attr,
                            n, n == 1 ? "" : "s"));
      }
      return {};
    }
    std::vector<double> out;
    std::istringstream in(v);
    std::string token;
    while (in >> token) {
      char* end = nullptr;
      const double x = std::strtod(token.c_str(), &end);
      if (end == token.c_str() || *end != '\0') {
        fail(e, fmt::format("{}: <{} {}=\"{}\">: '{}' is not a number", owner, e->Value(), attr, v, token));
      }
      if (!std::isfinite(x)) {
        fail(e, fmt::format("{}: <{} {}=\"{}\">: '{}' is not finite", owner, e->Value(), attr, v, token));
      }
      out.push_back(x);
    }
    if (out.size() != n) {
      fail(e, fmt::format("{}: <{} {}=\"{}\">: expected {} number{}, got {}", owner, e->Value(), attr, v, n,
                          n == 1 ? "" : "s", out.size()));
    }
    return out;
  }

  double number(const TiXmlElement* e, const char* attr, const std::string& owner, bool required_attr,
                double fallback) const {
    const auto v = numbers(e, attr, 1, owner, required_attr);
    return v.empty() ? fallback : v[0];
  }

  void origin(const TiXmlElement* parent, const std::string& owner) const {
    if (const TiXmlElement* o = parent->FirstChildElement("origin")) {
      numbers(o, "xyz", 3, owner, false);
      numbers(o, "rpy", 3, owner, false);
    }
  }

  void geometry(const TiXmlElement* holder, const std::string& owner) const {
    const TiXmlElement* g = holder->FirstChildElement("geometry");
    if (g == nullptr) fail(holder, fmt::format("{}: <{}> has no <geometry>", owner, holder->Value()));
    const TiXmlElement* shape = g->FirstChildElement();
    if (shape == nullptr) {
      fail(g, fmt::format("{}: empty <geometry> (expected one of box, sphere, cylinder, mesh)", owner));
    }
    const std::string type = shape->Value();
    auto positive = [&](const char* attr, std::size_t n) {
      for (double x : numbers(shape, attr, n, owner, true)) {
        if (x <= 0.0) fail(shape, fmt::format("{}: <{} {}> must be positive, got {}", owner, type, attr, x));
      }
    };
    if (type == "box") {
      positive("size", 3);
    } else if (type == "sphere") {
      positive("radius", 1);
    } else if (type == "cylinder") {
      positive("radius", 1);
      positive("length", 1);
    } else if (type == "mesh") {
      required(shape, "filename", owner);
      for (double x : numbers(shape, "scale", 3, owner, false)) {
        if (x == 0.0)
          fail(shape, fmt::format("{}: <mesh scale> has a zero factor (expected non-zero factors)", owner));
      }
    } else {
      fail(shape,
           fmt::format("{}: unknown geometry <{}> (expected box, sphere, cylinder or mesh)", owner, type));
    }
  }

 private:
  std::string source_;
};

struct XmlSummary {
  std::vector<std::string> link_order;
  std::vector<std::string> joint_order;
  std::map<std::string, int> joint_rows;
  // Where each link's <collision> elements are (row, column), in file order.
  std::map<std::string, std::vector<std::pair<int, int>>> collision_rows;
};

// What is wrong with input that is not XML at all (empty, binary, another format), before
// TinyXML reports it as an empty document; "" if it looks like XML.
std::string not_xml(const std::string& xml) {
  std::size_t begin = xml.compare(0, 3, "\xEF\xBB\xBF") == 0 ? 3 : 0;  // a UTF-8 byte order mark
  begin = xml.find_first_not_of(" \t\r\n", begin);
  if (begin == std::string::npos) {
    return xml.empty() ? "the file is empty (expected a URDF: an XML <robot> document)"
                       : "the file holds only white space (expected a URDF: an XML <robot> document)";
  }
  for (char c : xml) {
    const auto u = static_cast<unsigned char>(c);
    if (u < 0x20 && c != '\t' && c != '\n' && c != '\r') {
      return fmt::format("binary data (byte 0x{:02x}), not a URDF (expected an XML <robot> document)", u);
    }
  }
  // TinyXML (behind urdfdom too) reads a multi-byte character whole from its first byte: one cut
  // short by the end of the text makes it read past the buffer. XML text is UTF-8 here.
  if (std::string what = not_utf8_message(xml, "an XML <robot> document"); !what.empty()) return what;
  if (xml[begin] != '<') {
    std::string head = xml.substr(begin, std::min<std::size_t>(xml.find('\n', begin) - begin, 40));
    return fmt::format("not a URDF: the text begins with '{}' (expected an XML <robot> document)", head);
  }
  return {};
}

XmlSummary validate(const std::string& xml, const std::string& source) {
  XmlChecker check(source);
  if (const std::string what = not_xml(xml); !what.empty())
    throw ModelError(fmt::format("{}: {}", source, what));
  TiXmlDocument doc;
  doc.Parse(xml.c_str(), nullptr, TIXML_ENCODING_UTF8);
  if ((doc.Error() && doc.ErrorId() == TiXmlBase::TIXML_ERROR_DOCUMENT_EMPTY) ||
      (!doc.Error() && doc.RootElement() == nullptr)) {
    throw ModelError(
        fmt::format("{}: no XML element in the file (expected a URDF: an XML <robot> document)", source));
  }
  if (doc.Error()) {
    throw ModelError(
        fmt::format("{}:{}:{}: malformed XML: {}", source, doc.ErrorRow(), doc.ErrorCol(), doc.ErrorDesc()));
  }
  const TiXmlElement* robot = doc.RootElement();
  if (robot == nullptr || std::string(robot->Value()) != "robot") {
    check.fail(robot, "the root element is not <robot> (expected a URDF file)");
  }
  check.required(robot, "name", "robot");

  XmlSummary summary;
  std::map<std::string, const TiXmlElement*> links;
  for (const TiXmlElement* l = robot->FirstChildElement("link"); l; l = l->NextSiblingElement("link")) {
    const std::string name = check.required(l, "name", "link");
    const std::string owner = fmt::format("link '{}'", name);
    if (!links.emplace(name, l).second)
      check.fail(l, fmt::format("{}: defined twice (link names must be unique)", owner));
    summary.link_order.push_back(name);
    if (const TiXmlElement* in = l->FirstChildElement("inertial")) {
      check.origin(in, owner);
      const TiXmlElement* mass = in->FirstChildElement("mass");
      if (mass == nullptr) check.fail(in, fmt::format("{}: <inertial> has no <mass value=\"...\">", owner));
      const double m = check.number(mass, "value", owner, true, 0.0);
      if (m < 0.0) check.fail(mass, fmt::format("{}: negative mass {} (expected a mass >= 0 kg)", owner, m));
      if (const TiXmlElement* inertia = in->FirstChildElement("inertia")) {
        for (const char* a : {"ixx", "ixy", "ixz", "iyy", "iyz", "izz"})
          check.number(inertia, a, owner, true, 0.0);
      } else {
        check.fail(
            in,
            fmt::format("{}: <inertial> has no <inertia ixx=.. ixy=.. ixz=.. iyy=.. iyz=.. izz=..>", owner));
      }
    }
    for (const char* kind : {"collision", "visual"}) {
      for (const TiXmlElement* c = l->FirstChildElement(kind); c; c = c->NextSiblingElement(kind)) {
        check.origin(c, owner);
        check.geometry(c, owner);
        if (kind[0] == 'c') {
          const TiXmlElement* shape = c->FirstChildElement("geometry")->FirstChildElement();
          summary.collision_rows[name].emplace_back(shape->Row(), shape->Column());
        }
      }
    }
  }
  if (links.empty()) check.fail(robot, "the robot has no <link> (expected at least one)");

  std::map<std::string, std::string> parent_of;  // child link -> parent link
  for (const TiXmlElement* j = robot->FirstChildElement("joint"); j; j = j->NextSiblingElement("joint")) {
    const std::string name = check.required(j, "name", "joint");
    const std::string owner = fmt::format("joint '{}'", name);
    if (!summary.joint_rows.emplace(name, j->Row()).second) {
      check.fail(j, fmt::format("{}: defined twice (joint names must be unique)", owner));
    }
    summary.joint_order.push_back(name);
    const std::string type = check.required(j, "type", owner);
    if (type == "floating" || type == "planar") {
      check.fail(
          j, fmt::format("{}: type '{}' is not supported (expected revolute, continuous, prismatic or fixed)",
                         owner, type));
    }
    if (type != "revolute" && type != "continuous" && type != "prismatic" && type != "fixed") {
      check.fail(j, fmt::format("{}: unknown type '{}' (expected revolute, continuous, prismatic or fixed)",
                                owner, type));
    }
    check.origin(j, owner);
    std::string parent_child[2];
    const char* tags[2] = {"parent", "child"};
    for (int k = 0; k < 2; ++k) {
      const TiXmlElement* e = j->FirstChildElement(tags[k]);
      if (e == nullptr) check.fail(j, fmt::format("{}: has no <{} link=\"...\">", owner, tags[k]));
      parent_child[k] = check.required(e, "link", owner);
      if (!links.count(parent_child[k])) {
        check.fail(e, fmt::format("{}: {} link '{}' does not exist (expected the name of a <link>)", owner,
                                  tags[k], parent_child[k]));
      }
    }
    if (parent_child[0] == parent_child[1]) {
      check.fail(j, fmt::format("{}: parent and child are the same link '{}' (a kinematic loop)", owner,
                                parent_child[0]));
    }
    if (!parent_of.emplace(parent_child[1], parent_child[0]).second) {
      check.fail(
          j, fmt::format("{}: link '{}' already has a parent joint (a kinematic loop; URDF describes trees)",
                         owner, parent_child[1]));
    }
    if (const TiXmlElement* axis = j->FirstChildElement("axis")) {
      const auto a = check.numbers(axis, "xyz", 3, owner, false);
      if (type != "fixed" && !a.empty() && std::hypot(a[0], a[1], a[2]) < 1e-12) {
        check.fail(axis, fmt::format("{}: the axis is zero (expected a non-zero direction)", owner));
      }
    }
    const TiXmlElement* limit = j->FirstChildElement("limit");
    if (type == "revolute" || type == "prismatic") {
      if (limit == nullptr) {
        check.fail(j, fmt::format("{}: a {} joint needs <limit lower=.. upper=.. effort=.. velocity=..>",
                                  owner, type));
      }
      const double lo = check.number(limit, "lower", owner, false, 0.0);
      const double hi = check.number(limit, "upper", owner, false, 0.0);
      if (lo > hi)
        check.fail(limit, fmt::format("{}: lower limit {} is above upper limit {}", owner, lo, hi));
    }
    if (limit != nullptr) {
      for (const char* a : {"effort", "velocity"}) {
        const double v = check.number(limit, a, owner, type != "continuous" && type != "fixed", 0.0);
        if (v < 0.0) check.fail(limit, fmt::format("{}: negative {} limit {} (expected >= 0)", owner, a, v));
      }
    }
    if (const TiXmlElement* dyn = j->FirstChildElement("dynamics")) {
      check.number(dyn, "damping", owner, false, 0.0);
      check.number(dyn, "friction", owner, false, 0.0);
    }
  }
  // Exactly one root, and no cycle through parent links.
  std::vector<std::string> roots;
  for (const auto& name : summary.link_order) {
    if (!parent_of.count(name)) roots.push_back(name);
  }
  if (roots.size() != 1) {
    if (roots.empty())
      check.fail(robot, "every link has a parent (a kinematic loop; expected one root link)");
    check.fail(
        robot,
        fmt::format("{} root links ('{}', '{}', ...): the links do not form one tree (expected exactly one "
                    "link without a parent joint)",
                    roots.size(), roots[0], roots[1]));
  }
  for (const auto& [child, parent] : parent_of) {
    std::string at = parent;
    for (std::size_t steps = 0; parent_of.count(at); ++steps) {
      if (steps > links.size()) {
        check.fail(links.at(child),
                   fmt::format("link '{}' is on a kinematic loop (URDF describes trees)", child));
      }
      at = parent_of.at(at);
    }
  }
  return summary;
}

Transform to_transform(const urdf::Pose& pose) {
  const urdf::Rotation& r = pose.rotation;
  const Eigen::Quaterniond q(r.w, r.x, r.y, r.z);
  return {q.normalized().toRotationMatrix(), {pose.position.x, pose.position.y, pose.position.z}};
}

std::string source_folder(const std::string& source) {
  std::error_code ec;
  const std::filesystem::path p(source);
  if (std::filesystem::is_regular_file(p, ec)) return p.parent_path().string();
  return std::filesystem::current_path(ec).string();
}

}  // namespace

std::string resolve_mesh_uri(const std::string& uri, const std::string& base_dir, const ModelOptions& options,
                             std::string* tried) {
  namespace fs = std::filesystem;
  std::vector<fs::path> candidates;
  const std::string package = "package://", file = "file://";
  if (uri.compare(0, package.size(), package) == 0) {
    const std::string rest = uri.substr(package.size());
    const std::size_t slash = rest.find('/');
    const std::string name = rest.substr(0, slash);
    const std::string inside = slash == std::string::npos ? std::string() : rest.substr(slash + 1);
    if (auto it = options.packages.find(name); it != options.packages.end()) {
      candidates.push_back(fs::path(it->second) / inside);
    }
    std::vector<std::string> folders = options.package_path;
    if (const char* env = std::getenv("ROS_PACKAGE_PATH")) {
      std::string all = env;
      for (std::size_t at = 0; at <= all.size();) {
        const std::size_t end = std::min(all.find(':', at), all.size());
        if (end > at) folders.push_back(all.substr(at, end - at));
        at = end + 1;
      }
    }
    for (const std::string& f : folders) {
      candidates.push_back(fs::path(f) / name / inside);
      if (fs::path(f).filename() == name) candidates.push_back(fs::path(f) / inside);
    }
  } else if (uri.compare(0, file.size(), file) == 0) {
    candidates.emplace_back(uri.substr(file.size()));
  } else if (fs::path(uri).is_absolute()) {
    candidates.emplace_back(uri);
  } else {
    candidates.push_back(fs::path(base_dir) / uri);
  }
  std::error_code ec;
  for (const fs::path& c : candidates) {
    if (fs::is_regular_file(c, ec)) return c.lexically_normal().string();
  }
  if (tried) {
    tried->clear();
    for (const fs::path& c : candidates)
      *tried += (tried->empty() ? "" : ", ") + c.lexically_normal().string();
    if (tried->empty()) *tried = "no folder for that package";
  }
  return {};
}

std::vector<std::string> drawn_mesh_uris(const std::string& urdf_xml) {
  TiXmlDocument doc;
  doc.Parse(urdf_xml.c_str());
  std::vector<std::string> uris;
  const TiXmlElement* robot = doc.Error() ? nullptr : doc.FirstChildElement("robot");
  if (!robot) return uris;
  for (const TiXmlElement* l = robot->FirstChildElement("link"); l; l = l->NextSiblingElement("link")) {
    const char* kind = l->FirstChildElement("visual") ? "visual" : "collision";
    for (const TiXmlElement* v = l->FirstChildElement(kind); v; v = v->NextSiblingElement(kind)) {
      const TiXmlElement* g = v->FirstChildElement("geometry");
      const TiXmlElement* m = g ? g->FirstChildElement("mesh") : nullptr;
      const char* f = m ? m->Attribute("filename") : nullptr;
      if (f && std::find(uris.begin(), uris.end(), f) == uris.end()) uris.emplace_back(f);
    }
  }
  return uris;
}

class UrdfLoader {
 public:
  static RobotModel load(const std::string& xml, const std::string& source, const ModelOptions& options);
};

RobotModel UrdfLoader::load(const std::string& xml, const std::string& source, const ModelOptions& options) {
  const XmlSummary summary = validate(xml, source);
  console_bridge::setLogLevel(console_bridge::CONSOLE_BRIDGE_LOG_NONE);
  const urdf::ModelInterfaceSharedPtr urdf = urdf::parseURDF(xml);
  if (!urdf) throw ModelError(fmt::format("{}: urdfdom could not build a model from this file", source));

  RobotModel model;
  model.name_ = urdf->getName();
  model.source_ = source;
  model.X_WR_ = options.X_WR;
  model.gravity_ = options.gravity;

  // Assign every link to a body; actuated joints create bodies in file order, parents first.
  struct Placement {
    int body = -1;
    Transform X_BL;
    int depth = 0;  // fixed joints between the body link and this link
  };
  std::map<std::string, Placement> placed;
  std::map<std::string, int> link_rank;
  for (std::size_t i = 0; i < summary.link_order.size(); ++i)
    link_rank[summary.link_order[i]] = static_cast<int>(i);

  auto place_fixed_subtree = [&](const std::string& start) {
    std::vector<std::string> stack{start};
    while (!stack.empty()) {
      const std::string name = stack.back();
      stack.pop_back();
      const Placement& at = placed.at(name);
      for (const auto& j : urdf->getLink(name)->child_joints) {
        if (j->type != urdf::Joint::FIXED) continue;
        placed[j->child_link_name] = {at.body, at.X_BL * to_transform(j->parent_to_joint_origin_transform),
                                      at.depth + 1};
        stack.push_back(j->child_link_name);
      }
    }
  };

  const std::string root = urdf->getRoot()->name;
  model.bodies_.push_back(Body{root, -1, Transform{}, Eigen::Vector3d::UnitZ(), -1, 1.0, {}});
  placed[root] = {0, Transform{}, 0};
  place_fixed_subtree(root);

  std::vector<urdf::JointConstSharedPtr> pending;
  for (const auto& name : summary.joint_order) {
    auto j = urdf->getJoint(name);
    if (j->type != urdf::Joint::FIXED) pending.push_back(j);
  }
  while (!pending.empty()) {
    auto it = std::find_if(pending.begin(), pending.end(),
                           [&](const auto& j) { return placed.count(j->parent_link_name) > 0; });
    if (it == pending.end())
      throw ModelError(fmt::format("{}: joints not reachable from root link '{}'", source, root));
    const urdf::JointConstSharedPtr j = *it;
    pending.erase(it);
    const Placement& parent = placed.at(j->parent_link_name);
    Body body;
    body.name = j->child_link_name;
    body.parent = parent.body;
    body.X_PJ = parent.X_BL * to_transform(j->parent_to_joint_origin_transform);
    body.axis = Eigen::Vector3d(j->axis.x, j->axis.y, j->axis.z);
    if (body.axis.norm() < 1e-12) body.axis = Eigen::Vector3d::UnitX();  // urdfdom's default
    body.axis.normalize();
    model.bodies_.push_back(body);

    Joint joint;
    joint.name = j->name;
    joint.type = j->type == urdf::Joint::PRISMATIC    ? JointType::Prismatic
                 : j->type == urdf::Joint::CONTINUOUS ? JointType::Continuous
                                                      : JointType::Revolute;
    if (j->type != urdf::Joint::REVOLUTE && j->type != urdf::Joint::PRISMATIC &&
        j->type != urdf::Joint::CONTINUOUS) {
      throw ModelError(fmt::format("{}: joint '{}': unsupported type", source, j->name));
    }
    if (joint.type == JointType::Continuous) {
      joint.lower = -kInf;
      joint.upper = kInf;
    } else {
      joint.lower = j->limits->lower;
      joint.upper = j->limits->upper;
    }
    joint.velocity = (j->limits && j->limits->velocity > 0.0) ? j->limits->velocity : kInf;
    joint.effort = (j->limits && j->limits->effort > 0.0) ? j->limits->effort : kInf;
    if (j->limits && joint.type != JointType::Continuous && j->limits->velocity <= 0.0) {
      model.warnings_.push_back(
          fmt::format("{}: joint '{}': velocity limit 0, taken as unlimited", source, j->name));
    }
    if (j->dynamics) {
      joint.damping = j->dynamics->damping;
      joint.friction = j->dynamics->friction;
    }
    if (j->mimic) {
      model.warnings_.push_back(fmt::format(
          "{}: joint '{}': <mimic> is ignored, the joint is actuated independently", source, j->name));
    }
    model.joints_.push_back(joint);
    placed[j->child_link_name] = {static_cast<int>(model.bodies_.size()) - 1, Transform{}, 0};
    place_fixed_subtree(j->child_link_name);
  }

  // Frames (every link, in file order), inertias and collision geometry.
  for (const auto& link_name : summary.link_order) {
    const Placement& at = placed.at(link_name);
    const int frame = static_cast<int>(model.frames_.size());
    model.frames_.push_back(Frame{link_name, at.body, -1, at.X_BL});
    const urdf::LinkConstSharedPtr link = urdf->getLink(link_name);

    if (link->inertial) {
      const urdf::Inertial& in = *link->inertial;
      const Transform X_LC = to_transform(in.origin);
      Eigen::Matrix3d I_C;
      I_C << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
      const Eigen::Matrix3d I_L = X_LC.R * I_C * X_LC.R.transpose();
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(I_C);
      if (eig.eigenvalues().minCoeff() < -1e-12) {
        model.warnings_.push_back(
            fmt::format("{}: link '{}': inertia tensor is not positive semi-definite", source, link_name));
      }
      model.bodies_[at.body].inertia += spatial::Inertia::from_com(in.mass, X_LC.p, I_L).to_parent(at.X_BL);
    }

    bool has_mesh = false;
    int primitives = 0;
    const auto rows = summary.collision_rows.find(link_name);
    for (std::size_t ci = 0; ci < link->collision_array.size(); ++ci) {
      const auto& c = link->collision_array[ci];
      if (!c || !c->geometry) continue;
      CollisionShape shape;
      shape.body = at.body;
      shape.frame = frame;
      shape.X_BS = at.X_BL * to_transform(c->origin);
      switch (c->geometry->type) {
        case urdf::Geometry::SPHERE:
          shape.type = CollisionShape::Type::Sphere;
          shape.radius = static_cast<const urdf::Sphere&>(*c->geometry).radius;
          break;
        case urdf::Geometry::CYLINDER: {
          const auto& cyl = static_cast<const urdf::Cylinder&>(*c->geometry);
          shape.type = CollisionShape::Type::Capsule;
          shape.radius = cyl.radius;
          shape.length = cyl.length;
          break;
        }
        case urdf::Geometry::BOX: {
          const auto& box = static_cast<const urdf::Box&>(*c->geometry);
          shape.type = CollisionShape::Type::Box;
          shape.half_extents = 0.5 * Eigen::Vector3d(box.dim.x, box.dim.y, box.dim.z);
          break;
        }
        case urdf::Geometry::MESH: {
          has_mesh = true;
          if (options.meshes == ModelOptions::Meshes::Skeleton) continue;
          const auto& mesh = static_cast<const urdf::Mesh&>(*c->geometry);
          std::string where = source;
          if (rows != summary.collision_rows.end() && ci < rows->second.size()) {
            where = fmt::format("{}:{}:{}", source, rows->second[ci].first, rows->second[ci].second);
          }
          const std::string what = fmt::format("link '{}': collision mesh", link_name);
          std::string tried;
          const std::string path = resolve_mesh_uri(mesh.filename, source_folder(source), options, &tried);
          if (path.empty()) {
            if (options.missing_meshes_as_skeleton) {
              model.warnings_.push_back(
                  fmt::format("{}: {} '{}' not found (looked at {})", where, what, mesh.filename, tried));
              continue;
            }
            throw ModelError(
                fmt::format("{}: {} '{}' not found (looked at {}; expected a mesh file: for package:// set "
                            "ROS_PACKAGE_PATH, "
                            "a robot.packages entry in the scene or --package-path)",
                            where, what, mesh.filename, tried));
          }
          try {
            const MeshPoints points =
                load_mesh_points(path, Eigen::Vector3d(mesh.scale.x, mesh.scale.y, mesh.scale.z), what);
            const std::string named = fmt::format("{} '{}'", what, path);
            const ConvexDecomposition parts =
                decompose_convex(points, options.convex_parts, options.concavity, named);
            const int count = static_cast<int>(parts.parts.size());
            const Transform X_BM = shape.X_BS;  // the mesh frame
            for (int k = 0; k < count; ++k) {
              Eigen::Vector3d centre;
              ConvexHull hull = convex_hull(parts.parts[k], named, centre);
              hull.source = path;
              hull.mesh_vertices = static_cast<int>(points.points.size());
              hull.mesh_triangles = points.triangles;
              hull.part = k;
              hull.parts = count;
              cover_with_spheres(hull, options.sphere_budget);
              shape.type = CollisionShape::Type::Hull;
              shape.X_BS = X_BM * Transform(Eigen::Matrix3d::Identity(), centre);
              shape.radius = hull.radius;
              shape.hull = std::make_shared<const ConvexHull>(std::move(hull));
              if (k + 1 < count) {  // the last part goes the way of every shape, below
                model.shapes_.push_back(shape);
                ++primitives;
              }
            }
          } catch (const ModelError& e) {
            throw ModelError(fmt::format("{}: {}", where, e.what()));
          }
          break;
        }
        default:
          continue;
      }
      model.shapes_.push_back(shape);
      ++primitives;
    }
    if (primitives > 0) continue;

    // Skeleton capsules from the link frame to each child joint origin.
    const double r = options.skeleton_radius;
    int generated = 0;
    for (const auto& j : link->child_joints) {
      const Eigen::Vector3d b = to_transform(j->parent_to_joint_origin_transform).p;
      const double len = b.norm();
      if (len < kMinSkeletonSegment) continue;
      CollisionShape shape;
      shape.type = CollisionShape::Type::Capsule;
      shape.body = at.body;
      shape.frame = frame;
      shape.radius = r;
      shape.length = len;
      shape.generated = true;
      const Eigen::Matrix3d R =
          Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), b / len).toRotationMatrix();
      shape.X_BS = at.X_BL * Transform(R, 0.5 * b);
      model.shapes_.push_back(shape);
      ++generated;
    }
    // A leaf that is a real body (a mesh, a visual or a mass, not a dummy frame) gets a sphere
    // at its centre of mass.
    const bool real_body =
        has_mesh || !link->visual_array.empty() || (link->inertial && link->inertial->mass >= 1e-2);
    if (generated == 0 && real_body) {
      CollisionShape shape;
      shape.type = CollisionShape::Type::Sphere;
      shape.body = at.body;
      shape.frame = frame;
      shape.radius = r;
      shape.generated = true;
      shape.X_BS = at.X_BL * Transform(Eigen::Matrix3d::Identity(),
                                       link->inertial ? to_transform(link->inertial->origin).p
                                                      : Eigen::Vector3d::Zero());
      model.shapes_.push_back(shape);
      ++generated;
    }
    if (generated > 0) {
      model.warnings_.push_back(
          fmt::format("{}: link '{}': {} collision geometry, using {} generated {} of radius {} m along the "
                      "link skeleton (set primitives in <collision> to replace them)",
                      source, link_name, has_mesh ? "mesh" : "no", generated,
                      generated == 1 && link->child_joints.empty() ? "sphere" : "capsule(s)", r));
    }
  }
  for (Frame& f : model.frames_) {
    const auto link = urdf->getLink(f.name);
    if (link->getParent()) f.parent = model.frame_index(link->getParent()->name);
  }
  model.finalize();
  return model;
}

RobotModel RobotModel::from_urdf_string(const std::string& xml, const std::string& source_name,
                                        const ModelOptions& options) {
  return UrdfLoader::load(xml, source_name, options);
}

RobotModel RobotModel::from_urdf_file(const std::string& path, const ModelOptions& options) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    throw ModelError(
        fmt::format("{}: is a directory, not a URDF file (expected a readable URDF file)", path));
  }
  const std::optional<std::string> text = read_file_bytes(path);
  if (!text) throw ModelError(fmt::format("{}: cannot read the file (expected a readable URDF file)", path));
  return UrdfLoader::load(*text, path, options);
}

}  // namespace nullspace
