// gyroarray geometry: a platform's faces and frames, and the analytic precision of a
// chosen set of faces or of a sensor list from a YAML file.
#include <fmt/format.h>

#include <memory>

#include <gyroarray/core/errors.hpp>
#include <gyroarray/core/index_list.hpp>
#include <gyroarray/geometry/array.hpp>
#include <gyroarray/geometry/platform.hpp>
#include <gyroarray/io/array_yaml.hpp>
#include <gyroarray/io/report.hpp>

#include "cli_util.hpp"
#include "commands.hpp"

namespace gyroarray::cli {
namespace {

struct GeometryArgs {
  std::string platform = "icosahedron";
  std::string faces;
  std::string positions = "1";
  double sigma_dps = 0.04;
  std::string sigma_xyz;
  bool single_axis = false;
  bool testbed = false;
  int reference_face = 1;
  int reference_position = 1;
  std::string sensors_file;
  bool json = false;
  bool brief = false;
};

void run_geometry(const GeometryArgs& a) {
  using namespace geometry;
  nlohmann::json out;
  std::string text;
  const int rf = a.reference_face - 1, rp = a.reference_position - 1;

  if (!a.sensors_file.empty()) {
    const SensorArray array = io::parse_array(io::YNode::load_file(a.sensors_file));
    const Analysis an = analyze(array);
    out["array"] = io::to_json(array);
    out["analysis"] = io::to_json(an);
    text += io::array_table(array) + "\nanalytic precision (weighted least squares, (2.8)):\n" +
            io::analysis_table(an);
    print(a.json ? out.dump(2) + "\n" : text);
    return;
  }

  const Platform platform = platform_by_name(a.platform);
  if (rf < 0 || rf >= platform.face_count())
    throw InvalidInput(fmt::format("--reference-face {}: expected 1..{}", a.reference_face,
                                   platform.face_count()));
  if (rp < 0 || rp >= platform.mounting_positions(rf))
    throw InvalidInput(fmt::format("--reference-position {}: expected 1..{}",
                                   a.reference_position, platform.mounting_positions(rf)));
  out["platform"] = io::platform_to_json(platform, rf, rp);
  if (!a.brief) text += io::platform_table(platform, rf, rp);

  Eigen::Vector3d sig = Eigen::Vector3d::Constant(a.sigma_dps);
  if (!a.sigma_xyz.empty()) {
    const auto v = parse_number_list(a.sigma_xyz, "--sigma-xyz");
    if (v.size() != 3) throw InvalidInput("--sigma-xyz: expected three numbers sx,sy,sz [deg/s]");
    sig = Eigen::Vector3d(v[0], v[1], v[2]);
  }
  if (!(sig.minCoeff() > 0.0)) throw InvalidInput("--sigma/--sigma-xyz: expected values > 0 deg/s");

  std::vector<int> faces;
  std::vector<std::string> names;
  if (a.testbed) {
    if (platform.name() != "icosahedron")
      throw InvalidInput("--testbed: the test bed is the icosahedron (use --platform icosahedron)");
    const std::vector<int> table2 = testbed_table2_faces();
    for (std::size_t g = 0; g < table2.size(); ++g) {
      faces.push_back(table2[g] - 1);
      names.push_back(fmt::format("gyro {} on face {}", g + 1, table2[g]));
    }
  } else if (!a.faces.empty()) {
    faces = core::parse_one_based_list(a.faces, platform.face_count(), "--faces");
    for (int f : faces) names.push_back(fmt::format("face {}", f + 1));
  }
  if (faces.empty()) {
    print(a.json ? out.dump(2) + "\n" : text);
    return;
  }
  // 0-based, each in 1..(the most positions of any face); sensors_on_faces checks each
  // against its own face.
  const std::vector<int> positions =
      core::parse_one_based_list(a.positions, platform.most_mounting_positions(), "--positions", true);
  if (positions.size() != 1 && positions.size() != faces.size())
    throw InvalidInput(fmt::format("--positions: give one position or one per face ({} faces)",
                                   faces.size()));
  std::vector<Sensor> sensors = geometry::sensors_on_faces(
      platform, faces, positions, a.single_axis ? geometry::SensorKind::kSingleAxis : geometry::SensorKind::kTriad,
      rf, rp);
  for (std::size_t i = 0; i < sensors.size(); ++i)
    sensors[i].name = a.single_axis ? names[i] : names[i] + fmt::format(" pos {}", positions[positions.size() == 1 ? 0 : i] + 1);
  const SensorArray array(sensors, geometry::axis_sigmas(sensors, sig));
  const Analysis an = analyze(array);
  out["array"] = io::to_json(array);
  out["analysis"] = io::to_json(an);
  if (!a.brief) text += "\n" + io::array_table(array);
  text += fmt::format("\nanalytic precision of {} {} on {} (weighted least squares, (2.8)):\n",
                      sensors.size(), a.single_axis ? "single-axis sensors" : "triads",
                      platform.name());
  text += io::analysis_table(an);

  if (a.testbed) {
    // Gyros 1..k of Table 2 for k = 1..12, as the test bed grows.
    nlohmann::json prefix = nlohmann::json::array();
    text += fmt::format("\ntest bed grown gyro by gyro (Table 2 order), sigma = {:g} deg/s:\n",
                        sig(0));
    text += fmt::format("  {:>3}  {:>12}  {:>14}  {:>8}  {:>10}\n", "k", "trace(P)",
                        "mean 1-sigma", "IM %", "efficiency");
    for (std::size_t k = 1; k <= sensors.size(); ++k) {
      const std::vector<Sensor> sub(sensors.begin(), sensors.begin() + static_cast<long>(k));
      const Analysis ak = analyze(SensorArray(sub, geometry::axis_sigmas(sub, sig)));
      const double im = ak.improvement_percent ? *ak.improvement_percent : 0.0;
      text += fmt::format("  {:>3}  {:12.6g}  {:14.6g}  {:8.2f}  {:10.6f}\n", k, ak.trace,
                          ak.mean_sigma_dps, im, ak.efficiency ? *ak.efficiency : 0.0);
      prefix.push_back({{"k", k},
                        {"trace_P_dps2", ak.trace},
                        {"mean_sigma_dps", ak.mean_sigma_dps},
                        {"improvement_percent", im}});
    }
    text +=
        "  (identical isotropic triads: H^T H = k I for any orientations, so trace = 3 "
        "sigma^2/k whichever faces are used)\n";
    out["testbed_by_size"] = prefix;
  }
  print(a.json ? out.dump(2) + "\n" : text);
}

}  // namespace

void add_geometry_command(CLI::App& app) {
  auto args = std::make_shared<GeometryArgs>();
  CLI::App* cmd = app.add_subcommand(
      "geometry",
      "Print a platform's faces and mounting frames and the analytic precision "
      "(H^T R^-1 H)^-1 of a set of sensors on it.");
  cmd->footer(
      "Examples:\n"
      "  gyroarray geometry --testbed                      # the 12-gyro icosahedral test bed\n"
      "  gyroarray geometry --faces 1,5,9 --sigma 0.04     # triads on three faces\n"
      "  gyroarray geometry --platform dodecahedron --faces 1-6 --single-axis\n"
      "  gyroarray geometry --sensors my_array.yaml --json # any array (docs/array_yaml.md)");
  cmd->add_option("--platform", args->platform,
                  "icosahedron, tetrahedron, cube, octahedron, dodecahedron, truncated_icosahedron")
      ->capture_default_str();
  cmd->add_option("--faces", args->faces, "faces carrying a sensor: '1,3,5-8' or 'all' (1-based)");
  cmd->add_option("--positions", args->positions,
                  "mounting position (1-based: x along face edge p), one for all or one per face")
      ->capture_default_str();
  cmd->add_option("--sigma", args->sigma_dps, "white-noise 1-sigma of every axis [deg/s]")
      ->capture_default_str();
  cmd->add_option("--sigma-xyz", args->sigma_xyz,
                  "per-axis 1-sigma of each triad's x,y,z axes [deg/s], e.g. 0.03,0.04,0.06");
  cmd->add_flag("--single-axis", args->single_axis,
                "one single-axis sensor along each face's outward normal instead of a triad");
  cmd->add_flag("--testbed", args->testbed,
                "the thesis test bed: 12 triads on the faces of Table 2 (project numbering)");
  cmd->add_option("--reference-face", args->reference_face,
                  "face whose panel frame is the common reference frame (thesis: 1)")
      ->capture_default_str();
  cmd->add_option("--reference-position", args->reference_position,
                  "mounting position of the reference panel")
      ->capture_default_str();
  cmd->add_option("--sensors", args->sensors_file,
                  "YAML file with an explicit sensor list (see docs/array_yaml.md)")
      ->check(CLI::ExistingFile);
  cmd->add_flag("--json", args->json, "print JSON instead of tables");
  cmd->add_flag("--brief", args->brief, "omit the face and row tables");
  cmd->callback([args] { run_geometry(*args); });
}

}  // namespace gyroarray::cli
