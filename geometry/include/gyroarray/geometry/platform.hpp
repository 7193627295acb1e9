#pragma once
// Convex polyhedral platforms whose faces carry sensor panels, and cone arrangements.
//
// Numbering (deterministic, documented in docs/geometry.md):
// - vertices keep the order of their defining table (the icosahedron: REFERENCE.md
//   Table 1, vertex 1 = [0, 1, phi]);
// - faces are the planes of the convex hull, sorted by the outward unit normal: by
//   descending z, then by ascending azimuth atan2(y, x) in [0, 360) deg (rounded to
//   1e-9 so the order does not depend on round-off);
// - a face lists its vertices counter-clockwise seen from outside, starting at its
//   lowest-numbered vertex; face edge j runs from vertex j to vertex j+1 (cyclic);
// - mounting position p puts the panel's x axis along face edge p. So a triangle has
//   three positions 120 deg apart, a square four, a pentagon five, a hexagon six.
// C++ indices are 0-based; the command line and YAML files are 1-based.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

namespace gyroarray::geometry {

struct Face {
  std::vector<int> vertices;   ///< CCW seen from outside, starting at the lowest index
  Eigen::Vector3d normal;      ///< outward unit normal
  Eigen::Vector3d centroid;    ///< mean of the vertices
};

struct Edge {
  int a = 0, b = 0;            ///< vertex indices, a < b
};

class Platform {
 public:
  /// Builds the convex hull of `vertices` (which must all be hull vertices, in general
  /// position so every face has >= 3 vertices) and numbers faces as documented above.
  Platform(std::string name, std::vector<Eigen::Vector3d> vertices);

  const std::string& name() const { return name_; }
  const std::vector<Eigen::Vector3d>& vertices() const { return vertices_; }
  const std::vector<Face>& faces() const { return faces_; }
  const std::vector<Edge>& edges() const { return edges_; }
  int face_count() const { return static_cast<int>(faces_.size()); }
  /// Number of mounting positions of a face (its number of edges).
  int mounting_positions(int face) const;
  /// The most mounting positions of any face (the range a position list is read in).
  int most_mounting_positions() const;

  /// Frame of a panel on `face` in `position`, as R_platform_panel: its columns are the
  /// panel's x (along face edge `position`), y = z cross x and z (outward normal from the
  /// cross product of two edges), in platform coordinates.
  Eigen::Matrix3d face_frame(int face, int position) const;

  /// R_ref_panel: the panel frame of (face, position) expressed in the frame of
  /// (reference_face, reference_position). Thesis (5.2) uses gyro 1 on face 1.
  Eigen::Matrix3d frame_relative(int face, int position, int reference_face,
                                 int reference_position) const;

  /// Dihedral angle [deg] between two faces that share an edge (interior angle).
  double dihedral_angle_deg(int face_a, int face_b) const;
  /// Faces sharing an edge with `face`.
  std::vector<int> neighbours(int face) const;
  /// The face whose normal is opposite (to 1e-9), or -1.
  int antipodal_face(int face) const;

 private:
  void check_face(int face, const char* what) const;
  std::string name_;
  std::vector<Eigen::Vector3d> vertices_;
  std::vector<Face> faces_;
  std::vector<Edge> edges_;
};

/// Unit icosahedron of REFERENCE.md Table 1 (edge length 2, 12 vertices, 20 faces).
Platform icosahedron();
Platform tetrahedron();            ///< vertices (1,1,1), (1,-1,-1), (-1,1,-1), (-1,-1,1)
Platform cube();                   ///< vertices (+-1, +-1, +-1)
Platform octahedron();             ///< vertices +-e_x, +-e_y, +-e_z
Platform dodecahedron();           ///< 20 vertices, 12 pentagonal faces
Platform truncated_icosahedron();  ///< 60 vertices, 12 pentagons + 20 hexagons
/// Platform by name: icosahedron, tetrahedron, cube, octahedron, dodecahedron,
/// truncated_icosahedron. Throws InvalidInput listing the names otherwise.
Platform platform_by_name(const std::string& name);
std::vector<std::string> platform_names();

/// N unit axes at half-angle alpha from +z, equally spaced in azimuth starting at
/// azimuth0. alpha = 54.7356 deg (acos(1/sqrt 3)) makes a tight frame for N >= 3.
std::vector<Eigen::Vector3d> cone_axes(int n, double half_angle_deg,
                                       double azimuth0_deg = 0.0);

/// The test bed's gyro-to-face mapping, thesis Table 2 (1-based gyro -> 1-based face):
/// 1:1 2:14 3:13 4:12 5:4 6:3 7:5 8:7 9:20 10:16 11:9 12:19.
std::vector<int> testbed_table2_faces();

}  // namespace gyroarray::geometry
