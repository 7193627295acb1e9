#pragma once
// Rate sensors: 1 to 3 sensitive axes, each a unit vector in the body frame. A sensor is
// geometry only: its noise belongs to the array that holds it (SensorArray::R, the one
// noise model). Builders follow thesis (2.1) and (2.2).

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

namespace gyroarray::geometry {

class Platform;

/// One sensitive axis: its body-frame unit direction.
struct SensorAxis {
  Eigen::Vector3d direction_body = Eigen::Vector3d::UnitX();  ///< unit vector, body frame
};

/// A single-, two- or three-axis rate sensor.
struct Sensor {
  std::string name;               ///< free label used in reports ("gyro 3", "face 14")
  std::vector<SensorAxis> axes;   ///< 1 to 3 axes, in the sensor's own x, y, z order

  int axis_count() const { return static_cast<int>(axes.size()); }
  /// Throws InvalidInput if the axis count is not 1..3 or an axis is not unit length
  /// (to 1e-9).
  void validate() const;
};

/// A sensor and the white-noise 1-sigma of its x, y, z axis [deg/s] (a single-axis sensor
/// uses x, a two-axis one x and y) before it joins an array: the one form in which
/// builders (array YAML entries, fixed sensors of an optimisation, optimised geometries)
/// hand noise to SensorArray, which owns it from then on as R.
struct SensorSpec {
  Sensor sensor;
  Eigen::Vector3d sigma_xyz_dps = Eigen::Vector3d::Constant(1.0);
};

/// Axis from azimuth and elevation, thesis (2.1):
/// S = [cos(EL)cos(AZ), cos(EL)sin(AZ), sin(EL)].
Sensor single_axis_az_el(double azimuth_deg, double elevation_deg,
                         std::string name = {});

/// Axis along a given direction (normalised here; zero length is an error).
Sensor single_axis_along(const Eigen::Vector3d& direction_body, std::string name = {});

/// Planar axis from elevation in the x-y plane, thesis (2.2): S = [cos(EL), sin(EL), 0].
Sensor planar_axis(double elevation_deg, std::string name = {});

/// Three-axis gyro whose sensor x, y, z axes are the columns of R_body_sensor
/// (R_body_sensor rotates sensor-frame vectors into the body frame).
Sensor triad_from_rotation(const Eigen::Matrix3d& R_body_sensor, std::string name = {});
Sensor triad_from_quaternion(const Eigen::Quaterniond& q_body_sensor, std::string name = {});
/// Rotation vector (axis times angle) in radians.
Sensor triad_from_rotation_vector(const Eigen::Vector3d& rotation_vector_rad,
                                  std::string name = {});

/// Three-axis gyro on `face` of `platform` in mounting position `position` (0-based
/// indices), its axes expressed in the frame of (reference_face, reference_position)
/// as the thesis does with face 1 (5.2).
Sensor triad_on_face(const Platform& platform, int face, int position, int reference_face = 0,
                     int reference_position = 0, std::string name = {});

/// What a platform face carries: a three-axis gyro in a mounting position, or one
/// single-axis sensor along the face's outward normal.
enum class SensorKind { kTriad, kSingleAxis };
/// "triad" or "single-axis". Throws InvalidInput listing both.
SensorKind parse_sensor_kind(const std::string& text);
std::string to_string(SensorKind kind);

/// The one builder of sensors on platform faces (studies, simulate, geometry, search):
/// one sensor per entry of `face_indices` (0-based), a triad in mounting position
/// `position_indices[i]` (0-based; one entry for all faces or one per face) or a single
/// axis along the face normal, every axis expressed in the panel frame of
/// (reference_face_index, reference_position_index), thesis (5.2). Names are "face N"
/// with N 1-based.
std::vector<Sensor> sensors_on_faces(const Platform& platform, const std::vector<int>& face_indices,
                                     const std::vector<int>& position_indices, SensorKind kind,
                                     int reference_face_index = 0,
                                     int reference_position_index = 0);

/// White-noise 1-sigma of every row (sensors in order, axes in order, as SensorArray
/// stacks them) when each sensor's axis x, y, z has sigma_xyz_dps x, y, z; a single-axis
/// sensor takes x, a two-axis one x and y [deg/s]. The one place per-axis sigmas of
/// identical sensors become the rows of an array's noise model.
Eigen::VectorXd axis_sigmas(const std::vector<Sensor>& sensors, const Eigen::Vector3d& sigma_xyz_dps);
/// The same with one sigma_xyz_dps per sensor.
Eigen::VectorXd axis_sigmas(const std::vector<Sensor>& sensors,
                            const std::vector<Eigen::Vector3d>& sigma_xyz_dps);
/// The sensors of `specs` and the white-noise 1-sigma of every row.
std::vector<Sensor> sensors_of(const std::vector<SensorSpec>& specs);
Eigen::VectorXd axis_sigmas(const std::vector<SensorSpec>& specs);

/// Rotation matrix from a rotation vector [rad] (Rodrigues, exact at zero).
Eigen::Matrix3d rotation_from_vector(const Eigen::Vector3d& rotation_vector_rad);
/// Rotation vector [rad] of a proper rotation matrix (angle in [0, pi]).
Eigen::Vector3d rotation_vector_from(const Eigen::Matrix3d& R);

/// Azimuth and elevation [deg] of a unit direction, the inverse of (2.1).
Eigen::Vector2d az_el_deg(const Eigen::Vector3d& direction);

}  // namespace gyroarray::geometry
