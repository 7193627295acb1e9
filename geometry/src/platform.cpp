#include <gyroarray/geometry/platform.hpp>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include <gyroarray/core/errors.hpp>
#include <gyroarray/core/units.hpp>

namespace gyroarray::geometry {
namespace {

constexpr double kPlaneTol = 1e-9;

double azimuth_0_360(const Eigen::Vector3d& n) {
  if (std::abs(n.x()) < 1e-12 && std::abs(n.y()) < 1e-12) return 0.0;
  double az = rad_to_deg(std::atan2(n.y(), n.x()));
  if (az < 0.0) az += 360.0;
  if (az >= 360.0 - 1e-9) az = 0.0;
  return az;
}

double round9(double v) { return std::round(v * 1e9) / 1e9; }

}  // namespace

Platform::Platform(std::string name, std::vector<Eigen::Vector3d> vertices)
    : name_(std::move(name)), vertices_(std::move(vertices)) {
  const int n = static_cast<int>(vertices_.size());
  if (n < 4) throw InvalidInput("platform '" + name_ + "': needs at least 4 vertices");
  double scale = 0.0;
  for (const auto& v : vertices_) scale = std::max(scale, v.norm());
  const double tol = kPlaneTol * std::max(1.0, scale);

  // Convex hull by planes: every plane through three vertices with all vertices on
  // its inner side is a face plane. O(n^4) but n <= 60 for the shipped platforms.
  std::set<std::vector<int>> seen;
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j) {
      for (int k = j + 1; k < n; ++k) {
        Eigen::Vector3d normal =
            (vertices_[j] - vertices_[i]).cross(vertices_[k] - vertices_[i]);
        if (normal.norm() < tol) continue;
        normal.normalize();
        const double d = normal.dot(vertices_[i]);
        int above = 0, below = 0;
        std::vector<int> on;
        for (int m = 0; m < n; ++m) {
          const double s = normal.dot(vertices_[m]) - d;
          if (s > tol) ++above;
          else if (s < -tol) ++below;
          else on.push_back(m);
        }
        if (above > 0 && below > 0) continue;
        if (above > 0) normal = -normal;  // make it outward
        if (!seen.insert(on).second) continue;
        for (int c = 0; c < 3; ++c) {
          if (std::abs(normal(c)) < 1e-14) normal(c) = 0.0;  // no -0.0 in reports
        }
        Face f;
        f.normal = normal;
        f.centroid = Eigen::Vector3d::Zero();
        for (int m : on) f.centroid += vertices_[m];
        f.centroid /= static_cast<double>(on.size());
        // Order CCW seen from outside: angle about the normal.
        const Eigen::Vector3d u = (vertices_[on[0]] - f.centroid).normalized();
        const Eigen::Vector3d w = normal.cross(u);
        std::vector<std::pair<double, int>> ang;
        for (int m : on) {
          const Eigen::Vector3d r = vertices_[m] - f.centroid;
          ang.emplace_back(std::atan2(r.dot(w), r.dot(u)), m);
        }
        std::sort(ang.begin(), ang.end());
        std::vector<int> ordered;
        for (const auto& a : ang) ordered.push_back(a.second);
        std::rotate(ordered.begin(), std::min_element(ordered.begin(), ordered.end()),
                    ordered.end());
        f.vertices = ordered;
        faces_.push_back(f);
      }
    }
  }
  std::sort(faces_.begin(), faces_.end(), [](const Face& a, const Face& b) {
    const double za = round9(a.normal.z()), zb = round9(b.normal.z());
    if (za != zb) return za > zb;
    return round9(azimuth_0_360(a.normal)) < round9(azimuth_0_360(b.normal));
  });
  std::set<std::pair<int, int>> edge_set;
  for (const Face& f : faces_) {
    const int m = static_cast<int>(f.vertices.size());
    for (int e = 0; e < m; ++e) {
      const int a = f.vertices[e], b = f.vertices[(e + 1) % m];
      edge_set.insert({std::min(a, b), std::max(a, b)});
    }
  }
  for (const auto& e : edge_set) edges_.push_back({e.first, e.second});
}

void Platform::check_face(int face, const char* what) const {
  if (face < 0 || face >= face_count()) {
    throw InvalidInput(std::string(what) + " " + std::to_string(face + 1) + " is not a face of " +
                       name_ + " (faces are numbered 1.." + std::to_string(face_count()) +
                       ")");
  }
}

int Platform::mounting_positions(int face) const {
  check_face(face, "face");
  return static_cast<int>(faces_[face].vertices.size());
}

int Platform::most_mounting_positions() const {
  int m = 1;
  for (int f = 0; f < face_count(); ++f) m = std::max(m, mounting_positions(f));
  return m;
}

Eigen::Matrix3d Platform::face_frame(int face, int position) const {
  check_face(face, "face");
  const Face& f = faces_[face];
  const int m = static_cast<int>(f.vertices.size());
  if (position < 0 || position >= m) {
    throw InvalidInput("mounting position " + std::to_string(position + 1) + " on face " +
                       std::to_string(face + 1) + " of " + name_ + ": expected 1.." +
                       std::to_string(m));
  }
  const Eigen::Vector3d& p0 = vertices_[f.vertices[position]];
  const Eigen::Vector3d& p1 = vertices_[f.vertices[(position + 1) % m]];
  const Eigen::Vector3d& p2 = vertices_[f.vertices[(position + 2) % m]];
  const Eigen::Vector3d x = (p1 - p0).normalized();
  // z: cross product of two consecutive edges; CCW order makes it outward.
  const Eigen::Vector3d z = (p1 - p0).cross(p2 - p1).normalized();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d R;
  R.col(0) = x;
  R.col(1) = y;
  R.col(2) = z;
  return R;
}

Eigen::Matrix3d Platform::frame_relative(int face, int position, int reference_face,
                                         int reference_position) const {
  return face_frame(reference_face, reference_position).transpose() *
         face_frame(face, position);
}

std::vector<int> Platform::neighbours(int face) const {
  check_face(face, "face");
  std::vector<int> out;
  const auto& fv = faces_[face].vertices;
  for (int g = 0; g < face_count(); ++g) {
    if (g == face) continue;
    int shared = 0;
    for (int v : faces_[g].vertices)
      if (std::find(fv.begin(), fv.end(), v) != fv.end()) ++shared;
    if (shared >= 2) out.push_back(g);
  }
  return out;
}

double Platform::dihedral_angle_deg(int face_a, int face_b) const {
  check_face(face_a, "face");
  check_face(face_b, "face");
  const double c = std::clamp(faces_[face_a].normal.dot(faces_[face_b].normal), -1.0, 1.0);
  return 180.0 - rad_to_deg(std::acos(c));
}

int Platform::antipodal_face(int face) const {
  check_face(face, "face");
  for (int g = 0; g < face_count(); ++g) {
    if ((faces_[g].normal + faces_[face].normal).norm() < 1e-9) return g;
  }
  return -1;
}

namespace {
const double kPhi = (1.0 + std::sqrt(5.0)) / 2.0;

void add_even_permutations(std::vector<Eigen::Vector3d>& out, double a, double b, double c) {
  // All sign choices (skipping duplicate zeros) of the three cyclic permutations.
  const double base[3] = {a, b, c};
  for (int shift = 0; shift < 3; ++shift) {
    for (int s = 0; s < 8; ++s) {
      Eigen::Vector3d v;
      bool dup = false;
      for (int i = 0; i < 3; ++i) {
        const double val = base[(i + shift) % 3];
        const bool neg = (s >> i) & 1;
        if (neg && val == 0.0) dup = true;
        v(i) = neg ? -val : val;
      }
      if (!dup) out.push_back(v);
    }
  }
}
}  // namespace

Platform icosahedron() {
  const double p = kPhi;
  // REFERENCE.md Table 1, in its order.
  return Platform("icosahedron", {{0, 1, p}, {0, -1, p}, {0, 1, -p}, {0, -1, -p},
                                  {1, p, 0}, {-1, p, 0}, {1, -p, 0}, {-1, -p, 0},
                                  {p, 0, 1}, {-p, 0, 1}, {p, 0, -1}, {-p, 0, -1}});
}

Platform tetrahedron() {
  return Platform("tetrahedron", {{1, 1, 1}, {1, -1, -1}, {-1, 1, -1}, {-1, -1, 1}});
}

Platform cube() {
  std::vector<Eigen::Vector3d> v;
  for (int s = 0; s < 8; ++s)
    v.emplace_back((s & 1) ? -1 : 1, (s & 2) ? -1 : 1, (s & 4) ? -1 : 1);
  return Platform("cube", v);
}

Platform octahedron() {
  return Platform("octahedron", {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1},
                                 {0, 0, -1}});
}

Platform dodecahedron() {
  std::vector<Eigen::Vector3d> v;
  for (int s = 0; s < 8; ++s)
    v.emplace_back((s & 1) ? -1 : 1, (s & 2) ? -1 : 1, (s & 4) ? -1 : 1);
  add_even_permutations(v, 0.0, 1.0 / kPhi, kPhi);
  return Platform("dodecahedron", v);
}

Platform truncated_icosahedron() {
  // Even permutations of (0, +-1, +-3phi), (+-1, +-(2+phi), +-2phi),
  // (+-phi, +-2, +-(2phi+1)): 12 + 24 + 24 = 60 vertices, edge length 2.
  std::vector<Eigen::Vector3d> v;
  add_even_permutations(v, 0.0, 1.0, 3.0 * kPhi);
  add_even_permutations(v, 1.0, 2.0 + kPhi, 2.0 * kPhi);
  add_even_permutations(v, kPhi, 2.0, 2.0 * kPhi + 1.0);
  return Platform("truncated_icosahedron", v);
}

std::vector<std::string> platform_names() {
  return {"icosahedron", "tetrahedron", "cube", "octahedron", "dodecahedron",
          "truncated_icosahedron"};
}

Platform platform_by_name(const std::string& name) {
  if (name == "icosahedron") return icosahedron();
  if (name == "tetrahedron") return tetrahedron();
  if (name == "cube") return cube();
  if (name == "octahedron") return octahedron();
  if (name == "dodecahedron") return dodecahedron();
  if (name == "truncated_icosahedron") return truncated_icosahedron();
  std::string list;
  for (const auto& n : platform_names()) list += (list.empty() ? "" : ", ") + n;
  throw InvalidInput("unknown platform '" + name + "'; expected one of: " + list);
}

std::vector<Eigen::Vector3d> cone_axes(int n, double half_angle_deg, double azimuth0_deg) {
  if (n < 1) throw InvalidInput("cone: number of axes must be >= 1, got " + std::to_string(n));
  std::vector<Eigen::Vector3d> axes;
  const double a = deg_to_rad(half_angle_deg);
  for (int i = 0; i < n; ++i) {
    const double az = deg_to_rad(azimuth0_deg) + 2.0 * kPi * i / n;
    axes.emplace_back(std::sin(a) * std::cos(az), std::sin(a) * std::sin(az), std::cos(a));
  }
  return axes;
}

std::vector<int> testbed_table2_faces() {
  return {1, 14, 13, 12, 4, 3, 5, 7, 20, 16, 9, 19};
}

}  // namespace gyroarray::geometry
