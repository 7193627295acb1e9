#include <gyroarray/geometry/sensor.hpp>

#include <cmath>
#include <string>

#include <gyroarray/core/errors.hpp>
#include <gyroarray/core/units.hpp>
#include <gyroarray/geometry/platform.hpp>

namespace gyroarray::geometry {

void Sensor::validate() const {
  const std::string who = name.empty() ? std::string("sensor") : "sensor '" + name + "'";
  if (axes.empty() || axes.size() > 3) {
    throw InvalidInput(who + ": has " + std::to_string(axes.size()) +
                       " axes; a sensor has 1 to 3 sensitive axes");
  }
  for (std::size_t i = 0; i < axes.size(); ++i) {
    const double norm = axes[i].direction_body.norm();
    if (!std::isfinite(norm) || std::abs(norm - 1.0) > 1e-9) {
      throw InvalidInput(who + ": axis " + std::to_string(i) +
                         " is not a unit vector (norm " + std::to_string(norm) + ")");
    }
  }
}

Sensor single_axis_az_el(double azimuth_deg, double elevation_deg, std::string name) {
  const double az = deg_to_rad(azimuth_deg);
  const double el = deg_to_rad(elevation_deg);
  Sensor s;
  s.name = std::move(name);
  // Thesis (2.1).
  s.axes.push_back({Eigen::Vector3d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az),
                                    std::sin(el))});
  s.validate();
  return s;
}

Sensor single_axis_along(const Eigen::Vector3d& direction_body, std::string name) {
  const double norm = direction_body.norm();
  if (!(norm > 0.0) || !std::isfinite(norm)) {
    throw InvalidInput("single-axis sensor '" + name +
                       "': direction has zero or non-finite length");
  }
  Sensor s;
  s.name = std::move(name);
  s.axes.push_back({direction_body / norm});
  s.validate();
  return s;
}

Sensor planar_axis(double elevation_deg, std::string name) {
  const double el = deg_to_rad(elevation_deg);
  Sensor s;
  s.name = std::move(name);
  // Thesis (2.2), embedded in the body x-y plane.
  s.axes.push_back({Eigen::Vector3d(std::cos(el), std::sin(el), 0.0)});
  s.validate();
  return s;
}

Sensor triad_from_rotation(const Eigen::Matrix3d& R_body_sensor, std::string name) {
  const double orth = (R_body_sensor.transpose() * R_body_sensor -
                       Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (!(orth < 1e-9) || !(std::abs(R_body_sensor.determinant() - 1.0) < 1e-9)) {
    throw InvalidInput("triad '" + name +
                       "': R_body_sensor is not a proper rotation (orthonormality error " +
                       std::to_string(orth) + ", det " +
                       std::to_string(R_body_sensor.determinant()) + ")");
  }
  Sensor s;
  s.name = std::move(name);
  for (int i = 0; i < 3; ++i) {
    s.axes.push_back({R_body_sensor.col(i)});
  }
  s.validate();
  return s;
}

Sensor triad_from_quaternion(const Eigen::Quaterniond& q_body_sensor, std::string name) {
  const double n = q_body_sensor.norm();
  if (!(n > 0.0) || !std::isfinite(n)) {
    throw InvalidInput("triad '" + name + "': quaternion has zero or non-finite norm");
  }
  return triad_from_rotation(q_body_sensor.normalized().toRotationMatrix(), std::move(name));
}

Sensor triad_from_rotation_vector(const Eigen::Vector3d& rotation_vector_rad, std::string name) {
  return triad_from_rotation(rotation_from_vector(rotation_vector_rad), std::move(name));
}

Sensor triad_on_face(const Platform& platform, int face, int position, int reference_face,
                     int reference_position, std::string name) {
  const Eigen::Matrix3d R_ref_face =
      platform.frame_relative(face, position, reference_face, reference_position);
  if (name.empty()) {
    name = platform.name() + " face " + std::to_string(face + 1) + " pos " +
           std::to_string(position + 1);
  }
  return triad_from_rotation(R_ref_face, std::move(name));
}

SensorKind parse_sensor_kind(const std::string& text) {
  if (text == "triad") return SensorKind::kTriad;
  if (text == "single-axis") return SensorKind::kSingleAxis;
  throw InvalidInput("sensor '" + text + "': expected triad or single-axis");
}

std::string to_string(SensorKind kind) {
  return kind == SensorKind::kTriad ? "triad" : "single-axis";
}

std::vector<Sensor> sensors_on_faces(const Platform& platform, const std::vector<int>& face_indices,
                                     const std::vector<int>& position_indices, SensorKind kind,
                                     int reference_face_index, int reference_position_index) {
  if (position_indices.size() != 1 && position_indices.size() != face_indices.size())
    throw InvalidInput("positions: expected one mounting position for all faces or one per face (" +
                       std::to_string(face_indices.size()) + "), got " +
                       std::to_string(position_indices.size()));
  std::vector<Sensor> out;
  out.reserve(face_indices.size());
  for (std::size_t i = 0; i < face_indices.size(); ++i) {
    const int face = face_indices[i];
    const int position = position_indices[position_indices.size() == 1 ? 0 : i];
    const std::string name = "face " + std::to_string(face + 1);
    if (kind == SensorKind::kSingleAxis) {
      const Eigen::Vector3d normal_ref =
          platform.face_frame(reference_face_index, reference_position_index).transpose() *
          platform.faces()[static_cast<std::size_t>(face)].normal;
      out.push_back(single_axis_along(normal_ref, name));
    } else {
      out.push_back(triad_on_face(platform, face, position, reference_face_index,
                                  reference_position_index, name));
    }
  }
  return out;
}

Eigen::VectorXd axis_sigmas(const std::vector<Sensor>& sensors,
                            const std::vector<Eigen::Vector3d>& sigma_xyz_dps) {
  if (sigma_xyz_dps.size() != sensors.size())
    throw InvalidInput("sensor noise: expected one [x, y, z] sigma per sensor (" +
                       std::to_string(sensors.size()) + "), got " +
                       std::to_string(sigma_xyz_dps.size()));
  Eigen::Index rows = 0;
  for (const Sensor& s : sensors) rows += s.axis_count();
  Eigen::VectorXd out(rows);
  Eigen::Index r = 0;
  for (std::size_t i = 0; i < sensors.size(); ++i)
    for (int a = 0; a < sensors[i].axis_count(); ++a) out(r++) = sigma_xyz_dps[i](a);
  return out;
}

Eigen::VectorXd axis_sigmas(const std::vector<Sensor>& sensors, const Eigen::Vector3d& sigma_xyz_dps) {
  return axis_sigmas(sensors, std::vector<Eigen::Vector3d>(sensors.size(), sigma_xyz_dps));
}

std::vector<Sensor> sensors_of(const std::vector<SensorSpec>& specs) {
  std::vector<Sensor> out;
  out.reserve(specs.size());
  for (const SensorSpec& s : specs) out.push_back(s.sensor);
  return out;
}

Eigen::VectorXd axis_sigmas(const std::vector<SensorSpec>& specs) {
  std::vector<Eigen::Vector3d> sig;
  sig.reserve(specs.size());
  for (const SensorSpec& s : specs) sig.push_back(s.sigma_xyz_dps);
  return axis_sigmas(sensors_of(specs), sig);
}

Eigen::Matrix3d rotation_from_vector(const Eigen::Vector3d& rotation_vector_rad) {
  const double angle = rotation_vector_rad.norm();
  if (angle < 1e-300) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(angle, rotation_vector_rad / angle).toRotationMatrix();
}

Eigen::Vector3d rotation_vector_from(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.axis() * aa.angle();
}

Eigen::Vector2d az_el_deg(const Eigen::Vector3d& d) {
  const Eigen::Vector3d u = d.normalized();
  const double el = std::asin(std::clamp(u.z(), -1.0, 1.0));
  const double az = (std::abs(u.x()) < 1e-15 && std::abs(u.y()) < 1e-15)
                        ? 0.0
                        : std::atan2(u.y(), u.x());
  return {rad_to_deg(az), rad_to_deg(el)};
}

}  // namespace gyroarray::geometry
