// The candidate sites of an exhaustive search: problem builders for identical triads,
// single-axis sensors on face normals and mapped (physical) gyros, and the platform's
// rotation group expressed in the body frame (docs/optim.md, "Problem").
#include <algorithm>
#include <string>
#include <vector>

#include <gyroarray/core/errors.hpp>
#include <gyroarray/geometry/platform.hpp>
#include <gyroarray/optim/search.hpp>

namespace gyroarray::optim {

void SearchProblem::validate() const {
  if (sites.empty()) throw InvalidInput("search problem: no candidate sites");
  if (sites.size() > 4096) throw InvalidInput("search problem: more than 4096 sites");
  int g_prev = -1;
  for (std::size_t i = 0; i < sites.size(); ++i) {
    const Site& s = sites[i];
    if (s.group != g_prev && s.group != g_prev + 1) {
      throw InvalidInput("search problem: site " + std::to_string(i + 1) +
                         " ('" + s.label + "'): groups must be numbered 0, 1, ... in order");
    }
    g_prev = s.group;
    s.sensor_model.validate();
    for (int a = 0; a < s.sensor_model.axis_count(); ++a)
      if (!std::isfinite(s.sigma_xyz_dps(a)) || !(s.sigma_xyz_dps(a) > 0.0))
        throw InvalidInput("search problem: site " + std::to_string(i + 1) + " ('" + s.label +
                           "'): expected sigma_dps > 0 deg/s on every axis");
  }
}

geometry::SensorArray configuration_array(const SearchProblem& problem,
                                          const Configuration& configuration) {
  std::vector<geometry::Sensor> sensors;
  std::vector<Eigen::Vector3d> sigmas;
  for (int s : configuration.sites) {
    if (s < 0 || s >= static_cast<int>(problem.sites.size()))
      throw InvalidInput("configuration: site index out of range");
    geometry::Sensor m = problem.sites[static_cast<std::size_t>(s)].sensor_model;
    m.name = problem.sites[static_cast<std::size_t>(s)].label;
    sensors.push_back(m);
    sigmas.push_back(problem.sites[static_cast<std::size_t>(s)].sigma_xyz_dps);
  }
  const Eigen::VectorXd sigma_rows = geometry::axis_sigmas(sensors, sigmas);
  return geometry::SensorArray(std::move(sensors), sigma_rows);
}

std::vector<Eigen::Matrix3d> rotation_group(const geometry::Platform& platform) {
  std::vector<Eigen::Matrix3d> out;
  const Eigen::Matrix3d F0 = platform.face_frame(0, 0);
  const int n0 = platform.mounting_positions(0);
  double scale = 0.0;
  for (const auto& v : platform.vertices()) scale = std::max(scale, v.norm());
  for (int f = 0; f < platform.face_count(); ++f) {
    if (platform.mounting_positions(f) != n0) continue;
    for (int p = 0; p < n0; ++p) {
      const Eigen::Matrix3d R = platform.face_frame(f, p) * F0.transpose();
      bool ok = true;
      for (const auto& v : platform.vertices()) {
        const Eigen::Vector3d w = R * v;
        bool found = false;
        for (const auto& u : platform.vertices()) {
          if ((u - w).norm() < 1e-9 * scale) {
            found = true;
            break;
          }
        }
        if (!found) {
          ok = false;
          break;
        }
      }
      if (ok) out.push_back(R);
    }
  }
  return out;
}

namespace {

/// The platform's rotations and face normals in the body frame, the panel frame F_ref
/// of the reference panel: R_body = F_ref^T R_platform F_ref.
void fill_symmetry(SearchProblem& p, const geometry::Platform& platform, int reference_face_index,
                   int reference_position_index) {
  const Eigen::Matrix3d F_ref = platform.face_frame(reference_face_index, reference_position_index);
  for (const Eigen::Matrix3d& R_platform : rotation_group(platform))
    p.rotations_body.push_back(F_ref.transpose() * R_platform * F_ref);
  for (const auto& f : platform.faces()) p.face_normals_body.push_back(F_ref.transpose() * f.normal);
}

void check_reference(const geometry::Platform& platform, int reference_face_index,
                     int reference_position_index) {
  if (reference_face_index < 0 || reference_face_index >= platform.face_count())
    throw FieldError("reference_face", std::to_string(reference_face_index + 1) +
                                           ": expected 1.." + std::to_string(platform.face_count()));
  if (reference_position_index < 0 ||
      reference_position_index >= platform.mounting_positions(reference_face_index))
    throw FieldError("reference_position",
                     std::to_string(reference_position_index + 1) + ": expected 1.." +
                         std::to_string(platform.mounting_positions(reference_face_index)));
  (void)platform.face_frame(reference_face_index, reference_position_index);  // checks it
}

void check_position(const geometry::Platform& platform, int face_index, int position_index) {
  if (position_index < 0 || position_index >= platform.mounting_positions(face_index))
    throw FieldError("positions", "mounting position " + std::to_string(position_index + 1) +
                                      " on face " + std::to_string(face_index + 1) +
                                      ": expected 1.." +
                                      std::to_string(platform.mounting_positions(face_index)));
}

}  // namespace

SearchProblem identical_triads(const geometry::Platform& platform,
                               const Eigen::Vector3d& sigma_xyz_dps,
                               const std::vector<int>& position_indices, int reference_face_index,
                               int reference_position_index) {
  check_reference(platform, reference_face_index, reference_position_index);
  SearchProblem p;
  p.description = "identical triads on " + platform.name() +
                  (position_indices.empty() ? ", all mounting positions" : ", selected positions");
  for (int f = 0; f < platform.face_count(); ++f) {
    std::vector<int> positions = position_indices;
    if (positions.empty())
      for (int q = 0; q < platform.mounting_positions(f); ++q) positions.push_back(q);
    for (int q : positions) {
      check_position(platform, f, q);
      Site s;
      s.group = f;
      s.face = f;
      s.position = q;
      s.label = "face " + std::to_string(f + 1) + " pos " + std::to_string(q + 1);
      s.sensor_model = geometry::triad_on_face(platform, f, q, reference_face_index,
                                               reference_position_index, s.label);
      s.sigma_xyz_dps = sigma_xyz_dps;
      p.sites.push_back(std::move(s));
    }
  }
  fill_symmetry(p, platform, reference_face_index, reference_position_index);
  return p;
}

SearchProblem single_axis_normals(const geometry::Platform& platform, double sigma_dps,
                                  int reference_face_index, int reference_position_index) {
  check_reference(platform, reference_face_index, reference_position_index);
  SearchProblem p;
  p.description = "single-axis sensors along the face normals of " + platform.name();
  const Eigen::Matrix3d F_ref = platform.face_frame(reference_face_index, reference_position_index);
  for (int f = 0; f < platform.face_count(); ++f) {
    Site s;
    s.group = f;
    s.face = f;
    s.label = "face " + std::to_string(f + 1);
    const Eigen::Vector3d normal_body =
        F_ref.transpose() * platform.faces()[static_cast<std::size_t>(f)].normal;
    s.sensor_model = geometry::single_axis_along(normal_body, s.label);
    s.sigma_xyz_dps = Eigen::Vector3d::Constant(sigma_dps);
    p.sites.push_back(std::move(s));
  }
  fill_symmetry(p, platform, reference_face_index, reference_position_index);
  return p;
}

SearchProblem mapped_triads(const geometry::Platform& platform,
                            const std::vector<int>& face_indices,
                            const std::vector<int>& position_indices,
                            const std::vector<Eigen::Vector3d>& sigma_xyz_dps,
                            int reference_face_index, int reference_position_index) {
  check_reference(platform, reference_face_index, reference_position_index);
  const std::size_t n = face_indices.size();
  if (n == 0) throw FieldError("mapping", "no mapped gyro");
  if (position_indices.size() != 1 && position_indices.size() != n)
    throw FieldError("positions", "give one mounting position or one per gyro (" +
                                      std::to_string(n) + " gyros)");
  if (sigma_xyz_dps.size() != 1 && sigma_xyz_dps.size() != n)
    throw FieldError("sigma_dps", "give one x, y, z triple or one per gyro (" +
                                      std::to_string(n) + " gyros)");
  for (std::size_t i = 0; i < n; ++i) {
    if (face_indices[i] < 0 || face_indices[i] >= platform.face_count())
      throw FieldError("mapping", "face " + std::to_string(face_indices[i] + 1) + " of gyro " +
                                      std::to_string(i + 1) + ": expected 1.." +
                                      std::to_string(platform.face_count()));
    check_position(platform, face_indices[i], position_indices[position_indices.size() == 1 ? 0 : i]);
  }
  // Sort sensors by face so that groups are in order; a face carries one sensor.
  std::vector<std::size_t> order(n);
  for (std::size_t i = 0; i < n; ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return face_indices[a] < face_indices[b];
  });
  SearchProblem p;
  p.description = "given sensors on " + platform.name() + " (fixed sensor-to-face mapping)";
  for (std::size_t j = 0; j < n; ++j) {
    const std::size_t i = order[j];
    if (j > 0 && face_indices[i] == face_indices[order[j - 1]])
      throw FieldError("mapping", "face " + std::to_string(face_indices[i] + 1) +
                                      " carries two gyros");
    Site s;
    s.group = static_cast<int>(j);
    s.face = face_indices[i];
    s.position = position_indices[position_indices.size() == 1 ? 0 : i];
    s.sensor = static_cast<int>(i);
    s.label = "gyro " + std::to_string(i + 1) + " (face " + std::to_string(s.face + 1) +
              " pos " + std::to_string(s.position + 1) + ")";
    s.sensor_model = geometry::triad_on_face(platform, s.face, s.position, reference_face_index,
                                             reference_position_index, s.label);
    s.sigma_xyz_dps = sigma_xyz_dps[sigma_xyz_dps.size() == 1 ? 0 : i];
    p.sites.push_back(std::move(s));
  }
  fill_symmetry(p, platform, reference_face_index, reference_position_index);
  return p;
}

std::string to_string(SiteSensor sensor) {
  return sensor == SiteSensor::kTriad ? "triad" : "single-axis";
}

SearchProblem build_search_problem(const SearchSetup& setup) {
  const geometry::Platform platform = geometry::platform_by_name(setup.platform);
  const int rf = setup.reference_face_index, rp = setup.reference_position_index;
  if (!setup.mapped()) {
    if (setup.sensor == SiteSensor::kSingleAxis)
      return single_axis_normals(platform, setup.sigma_xyz_dps(0), rf, rp);
    return identical_triads(platform, setup.sigma_xyz_dps, setup.position_indices, rf, rp);
  }
  if (setup.sensor != SiteSensor::kTriad)
    throw FieldError("sensor", "mapped gyros are triads (sensor: triad)");
  if (setup.testbed && !setup.mapped_face_indices.empty())
    throw FieldError("mapping", "give the test bed or a list of faces, not both");
  std::vector<int> faces = setup.mapped_face_indices;
  if (setup.testbed) {
    if (platform.name() != "icosahedron")
      throw FieldError("mapping", "the test bed is the icosahedron, not " + platform.name());
    faces.clear();
    for (int face_number : geometry::testbed_table2_faces()) faces.push_back(face_number - 1);
  }
  const std::vector<int> positions =
      setup.position_indices.empty() ? std::vector<int>{0} : setup.position_indices;
  std::vector<Eigen::Vector3d> sigmas = setup.mapped_sigma_xyz_dps;
  if (sigmas.empty()) sigmas = {setup.sigma_xyz_dps};
  return mapped_triads(platform, faces, positions, sigmas, rf, rp);
}

}  // namespace gyroarray::optim
