// The 12-gyro icosahedral test bed (thesis Table 2): analytic 1-sigma of the fused rate,
// (2.8), and a short Monte-Carlo check of it. Exits 1 when the two disagree or Table 3's
// k = 12 value (0.0115 deg/s) is not reproduced.
#include <cmath>
#include <cstdio>

#include <gyroarray/geometry/array.hpp>
#include <gyroarray/geometry/platform.hpp>
#include <gyroarray/sim/monte_carlo.hpp>

int main() {
  using namespace gyroarray;
  const geometry::Platform ico = geometry::icosahedron();
  std::vector<geometry::Sensor> triads;
  for (int face_number : geometry::testbed_table2_faces())
    triads.push_back(geometry::triad_on_face(ico, face_number - 1, 0));
  const geometry::SensorArray array(triads, 0.04);  // white-noise 1-sigma of every axis [deg/s]
  const geometry::Analysis a = geometry::analyze(array);

  sim::SimOptions o;
  o.duration_s = 10.0;
  o.trials = 4;
  o.quant_step_dps = 0.0;
  o.quantization = sim::Quantization::kNone;
  const sim::MonteCarlo mc(array, o);
  const sim::SimSummary s = mc.summarize(mc.run(0, o.trials));

  std::printf("test bed, 12 triads: analytic mean 1-sigma %.4f deg/s (Table 3: 0.0115)\n",
              a.mean_sigma_dps);
  for (int axis = 0; axis < 3; ++axis)
    std::printf("  axis %d: simulated %.5f deg/s, predicted %.5f deg/s\n", axis,
                s.simulated_sigma_dps[axis], s.predicted_sigma_dps[axis]);
  // 4 trials x 1000 samples: the sample std has a relative std of 1/sqrt(2 * 3999) = 1.1 %;
  // 5 % is 4.5 of those (false failure below 1e-5).
  bool ok = std::round(a.mean_sigma_dps * 1e4) == 115.0;
  for (int axis = 0; axis < 3; ++axis)
    ok = ok && std::abs(s.simulated_sigma_dps[axis] / s.predicted_sigma_dps[axis] - 1.0) < 0.05;
  return ok ? 0 : 1;
}
