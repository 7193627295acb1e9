// Symmetry of a search problem: which platform rotations map the sites onto themselves
// (verified axis by axis), and the tables of the canonical orbit enumeration
// (docs/optim.md, "Symmetry and its exactness argument").
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "detail/search_plan.hpp"

namespace gyroarray::optim::detail {
namespace {

using std::size_t;

/// Permutation of the sites induced by the body-frame rotation R_body, or empty when it
/// does not map the site set onto itself sensor by sensor (axes equal up to sign, same
/// sigmas, faces mapped to faces).
std::vector<int> site_permutation(const SearchProblem& p, const Eigen::Matrix3d& R_body) {
  const int n = static_cast<int>(p.sites.size());
  std::vector<int> perm(static_cast<size_t>(n), -1);
  std::vector<char> used(static_cast<size_t>(n), 0);
  for (int t = 0; t < n; ++t) {
    const Site& st = p.sites[static_cast<size_t>(t)];
    if (st.face < 0 || st.face >= static_cast<int>(p.face_normals_body.size())) return {};
    const Eigen::Vector3d normal_image_body =
        R_body * p.face_normals_body[static_cast<size_t>(st.face)];
    int face_image = -1;
    for (size_t f = 0; f < p.face_normals_body.size(); ++f) {
      if ((p.face_normals_body[f] - normal_image_body).norm() < 1e-9) face_image = static_cast<int>(f);
    }
    if (face_image < 0) return {};
    // A site on the image face carrying the rotated sensor: axes equal (first pass) or
    // equal up to sign (a a^T is the same). Exact matches first, so that sites which
    // differ only by axis signs (the cube's opposite edges give such pairs) are mapped the
    // way the rotation maps the panel frames, keeping the action transitive.
    for (int pass = 0; pass < 2 && perm[static_cast<size_t>(t)] < 0; ++pass) {
      for (int u = 0; u < n && perm[static_cast<size_t>(t)] < 0; ++u) {
        const Site& su = p.sites[static_cast<size_t>(u)];
        if (used[static_cast<size_t>(u)] || su.face != face_image) continue;
        if (su.sensor_model.axis_count() != st.sensor_model.axis_count()) continue;
        bool same = true;
        for (int i = 0; i < st.sensor_model.axis_count() && same; ++i) {
          const auto& at = st.sensor_model.axes[static_cast<size_t>(i)];
          const auto& au = su.sensor_model.axes[static_cast<size_t>(i)];
          const double c = (R_body * at.direction_body).dot(au.direction_body);
          same = std::abs((pass == 0 ? c : std::abs(c)) - 1.0) < 1e-9 &&
                 std::abs(st.sigma_xyz_dps(i) - su.sigma_xyz_dps(i)) <= 1e-12 * st.sigma_xyz_dps(i);
        }
        if (same) {
          perm[static_cast<size_t>(t)] = u;
          used[static_cast<size_t>(u)] = 1;
        }
      }
    }
    if (perm[static_cast<size_t>(t)] < 0) return {};
  }
  return perm;
}

}  // namespace

std::vector<std::vector<int>> verified_site_permutations(const SearchProblem& problem) {
  // A rotation can only act on configurations when "one sensor per group" means "one
  // sensor per face".
  for (const Site& s : problem.sites) {
    for (const Site& t : problem.sites)
      if ((s.group == t.group) != (s.face == t.face)) return {};
  }
  std::vector<std::vector<int>> perms;
  for (const Eigen::Matrix3d& R_body : problem.rotations_body) {
    std::vector<int> perm = site_permutation(problem, R_body);
    if (!perm.empty()) perms.push_back(std::move(perm));
  }
  return perms;
}

std::vector<int> inversion_permutation(const SearchProblem& problem) {
  for (const Site& s : problem.sites) {
    for (const Site& t : problem.sites)
      if ((s.group == t.group) != (s.face == t.face)) return {};
  }
  return site_permutation(problem, -Eigen::Matrix3d::Identity());
}

void build_canonical_tables(Impl& im, const std::vector<std::vector<int>>& permutations,
                            const std::vector<int>& sigma) {
  const int n = im.n_sites;
  constexpr std::size_t kW = Impl::kStride;
  auto ix = [](int row, int col) { return static_cast<std::size_t>(row) * kW + static_cast<std::size_t>(col); };
  std::vector<std::uint8_t> act(kW * kW, 0);  // act[t 64 + s] = g_t(s)
  for (const auto& p : permutations)
    for (int s = 0; s < n; ++s) act[ix(p[0], s)] = static_cast<std::uint8_t>(p[static_cast<std::size_t>(s)]);
  im.image_of.assign(kW * kW, 0);
  for (int a = 0; a < n; ++a)
    for (int u = 0; u < n; ++u) im.image_of[ix(a, u)] = act[ix(u, a)];
  im.rel.assign(kW * kW, 0);
  for (int t = 0; t < n; ++t)
    for (int s = 0; s < n; ++s) im.rel[ix(t, act[ix(t, s)])] = static_cast<std::uint8_t>(s);
  im.pre.assign(kW * kW, 0);
  for (int a = 0; a < n; ++a)
    for (int t = 0; t < n; ++t) im.pre[ix(a, act[ix(t, a)])] = static_cast<std::uint8_t>(t);
  const std::size_t nn = static_cast<std::size_t>(n);
  // The inversion, when it is an involution of the sites commuting with every rotation.
  im.inversion = !sigma.empty();
  for (int s = 0; s < n && im.inversion; ++s) {
    if (sigma[static_cast<size_t>(sigma[static_cast<size_t>(s)])] != s) im.inversion = false;
    for (int t = 0; t < n && im.inversion; ++t)
      if (sigma[act[ix(t, s)]] != act[ix(t, sigma[static_cast<size_t>(s)])]) im.inversion = false;
  }
  if (im.inversion && sigma[0] == 0) im.inversion = false;  // would fix site 0: not a new half
  im.rel_inverted.assign(kW * kW, 0);
  im.omega_inverse.assign(kW, 0);
  if (im.inversion) {
    const int s0 = sigma[0];
    std::vector<int> omega(nn);
    for (int s = 0; s < n; ++s) omega[static_cast<size_t>(s)] = sigma[act[ix(s0, s)]];
    for (int s = 0; s < n; ++s) im.omega_inverse[static_cast<size_t>(omega[static_cast<size_t>(s)])] = static_cast<std::uint8_t>(s);
    for (int t = 0; t < n; ++t)
      for (int u = 0; u < n; ++u)
        im.rel_inverted[ix(t, u)] = static_cast<std::uint8_t>(omega[im.rel[ix(t, u)]]);
  }
  im.allowed.assign(kW * kW, 0);
  for (int a = 1; a < n; ++a) {
    for (int t = 0; t < n; ++t) {
      std::uint64_t mask = 0;
      for (int u = 0; u < n; ++u) {
        if (u == t || im.site_group[static_cast<size_t>(u)] == im.site_group[static_cast<size_t>(t)]) continue;
        if (im.rel[ix(t, u)] < a || im.rel[ix(u, t)] < a) continue;
        if (im.inversion && (im.rel_inverted[ix(t, u)] < a || im.rel_inverted[ix(u, t)] < a)) continue;
        mask |= std::uint64_t{1} << u;
      }
      im.allowed[ix(a, t)] = mask;
    }
    if (im.allowed[ix(a, 0)] >> a & 1) im.second_sites.push_back(a);
  }
  const int order = im.inversion ? 2 * n : n;  // of the group acting
  im.weight_of_stabilizer.assign(static_cast<size_t>(order) + 1, 0);
  for (int s = 1; s <= order; ++s)
    if (order % s == 0) im.weight_of_stabilizer[static_cast<size_t>(s)] = static_cast<std::uint64_t>(order / s);
  im.canonical = true;
}

}  // namespace gyroarray::optim::detail
