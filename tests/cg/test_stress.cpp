// Contact stress of a resting packing (issue 3, item 4): the hydrostatic profile and the virial.
// The packing is made here by a small frictionless DEM relaxation (linear spring-dashpot, O(N^2)
// pairs): spheres dropped into a box with a floor and four frictionless side walls, damped until
// every sphere is at rest, then every contact recorded with its force and branch vector.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "cg_test_util.hpp"
#include "hourglass/cg/accumulator.hpp"

using namespace hourglass;
using namespace hourglass::cg;

namespace {

constexpr double kRadius = 0.005, kBox = 0.06, kDensity = 2500.0, kG = 9.81;
constexpr double kStiffness = 2000.0;  // [N/m]: overlaps stay below 1% of a diameter

struct Packing {
  Snapshot snap;
  double max_imbalance = 0.0;  // max over spheres of |sum of forces + weight| / weight
  double top = 0.0;
};

Packing relax_packing(int n, std::uint64_t seed) {
  Rng rng(seed);
  const double mass = kDensity * 4.0 / 3.0 * std::numbers::pi * std::pow(kRadius, 3);
  std::vector<Vec3> x, v(static_cast<std::size_t>(n));
  const int per_row = 5;
  const double pitch = kBox / per_row;
  for (int i = 0; i < n; ++i) {
    const int layer = i / (per_row * per_row), in = i % (per_row * per_row);
    x.push_back({(in % per_row + 0.5) * pitch + rng.uniform(-1e-3, 1e-3), (in / per_row + 0.5) * pitch + rng.uniform(-1e-3, 1e-3),
                 kRadius + layer * 1.2 * pitch + rng.uniform(0.0, 1e-3)});
  }
  const double meff = 0.5 * mass;
  const double damp_pair = 2.0 * 0.5 * std::sqrt(kStiffness * meff), damp_wall = 2.0 * 0.5 * std::sqrt(kStiffness * mass);
  const double dt = 1e-4, drag = 8.0;  // drag [1/s] on every sphere brings the pile to rest
  std::vector<Vec3> f(static_cast<std::size_t>(n));
  // Walls: 0 floor z = 0, 1..4 the side planes x = 0, x = L, y = 0, y = L (frictionless).
  auto walls = [&](std::size_t i, auto&& emit) {
    const Vec3& p = x[i];
    const double gaps[5] = {p.z, p.x, kBox - p.x, p.y, kBox - p.y};
    const Vec3 normals[5] = {{0, 0, 1}, {1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}};
    for (int w = 0; w < 5; ++w)
      if (gaps[w] < kRadius) emit(w, normals[w], kRadius - gaps[w]);
  };
  auto forces = [&](bool record, Snapshot* out) {
    for (auto& fi : f) fi = Vec3{0.0, 0.0, -mass * kG};
    for (std::size_t i = 0; i < x.size(); ++i)
      for (std::size_t j = i + 1; j < x.size(); ++j) {
        const Vec3 br = x[i] - x[j];
        const double d2 = norm2(br);
        if (d2 >= 4 * kRadius * kRadius) continue;
        const double dist = std::sqrt(d2);
        const Vec3 nrm = br / dist;
        const double fn = std::max(0.0, kStiffness * (2 * kRadius - dist) - damp_pair * dot(v[i] - v[j], nrm));
        f[i] += fn * nrm;
        f[j] -= fn * nrm;
        if (record) {
          out->pair_contacts.i.push_back(static_cast<std::int64_t>(i));
          out->pair_contacts.j.push_back(static_cast<std::int64_t>(j));
          out->pair_contacts.force.insert(out->pair_contacts.force.end(), {fn * nrm.x, fn * nrm.y, fn * nrm.z});
          out->pair_contacts.branch.insert(out->pair_contacts.branch.end(), {br.x, br.y, br.z});
        }
      }
    for (std::size_t i = 0; i < x.size(); ++i)
      walls(i, [&](int w, const Vec3& nrm, double overlap) {
        const double fn = std::max(0.0, kStiffness * overlap - damp_wall * dot(v[i], nrm));
        f[i] += fn * nrm;
        if (record) {
          const Vec3 point = x[i] - kRadius * nrm;
          out->wall_contacts.id.push_back(static_cast<std::int64_t>(i));
          out->wall_contacts.wall.push_back(w);
          out->wall_contacts.force.insert(out->wall_contacts.force.end(), {fn * nrm.x, fn * nrm.y, fn * nrm.z});
          out->wall_contacts.point.insert(out->wall_contacts.point.end(), {point.x, point.y, point.z});
        }
      });
  };
  for (int step = 0; step < 40000; ++step) {
    forces(false, nullptr);
    double ke = 0.0;
    for (std::size_t i = 0; i < x.size(); ++i) {
      v[i] += (dt / mass) * (f[i] - mass * drag * v[i]);
      x[i] += dt * v[i];
      ke += 0.5 * mass * norm2(v[i]);
    }
    if (step > 5000 && ke < 1e-16 * n) break;
  }
  Packing pk;
  pk.snap.has_contacts = true;
  forces(true, &pk.snap);
  for (std::size_t i = 0; i < x.size(); ++i) {
    cgtest::add_particle(pk.snap, static_cast<std::int64_t>(i), x[i].x, x[i].y, x[i].z, v[i].x, v[i].y, v[i].z, kRadius, mass);
    pk.max_imbalance = std::max(pk.max_imbalance, norm(f[i]) / (mass * kG));
    pk.top = std::max(pk.top, x[i].z + kRadius);
  }
  return pk;
}

const Packing& packing() {
  static const Packing pk = relax_packing(250, 17);
  return pk;
}

}  // namespace

TEST(ContactStress, PackingIsAtRest) {
  const Packing& pk = packing();
  EXPECT_LT(pk.max_imbalance, 1e-3);
  EXPECT_GT(pk.snap.pair_contacts.size(), 400u);
  EXPECT_GT(pk.snap.wall_contacts.size(), 50u);
  EXPECT_GT(pk.top, 5 * 2 * kRadius);
}

// Issue 3, acceptance 4 (hydrostatics): -sigma^c_zz averaged over a horizontal slab equals the
// weight per unit area of the grains above that height, within 2%, at several heights. Plane
// averages are the grid's sums over x, y across the box and the kernel's reach beyond it; a slab
// is 2 diameters thick, and the weight above is averaged over the same slab. (A plane alone sees
// the floor's crystalline layers through the kernel: a layer centred within w of the plane is
// half counted, which the slab average removes.) The same profile against the coarse-grained
// weight above, g int_z rho dz', holds to 0.3% at every height more than h above the floor
// (closer, the floor's reaction is smeared into the field by the kernel).
TEST(ContactStress, HydrostaticProfile) {
  const Packing& pk = packing();
  const double w = kRadius, h = 3 * w, dx = w / 2, dz = w / 4, d = 2 * kRadius;
  Settings s;
  s.width = w;
  s.fields.kinetic_stress = false;
  s.grid = GridSpec::cartesian(Axis::with_spacing(-h, kBox + h, dx), Axis::with_spacing(-h, kBox + h, dx),
                               Axis::with_spacing(0.0, pk.top + h, dz));
  const FieldSet f = coarse_grain(s, pk.snap);
  const auto& szz = f.field("contact_stress");
  const std::size_t zz = szz.component("zz");
  const auto nxy = static_cast<std::size_t>(s.grid.axes[0].n * s.grid.axes[1].n);
  const auto nz = static_cast<std::size_t>(s.grid.axes[2].n);
  const double area = kBox * kBox;
  std::vector<double> stress(nz, 0.0), mass(nz, 0.0);  // plane averages of -sigma_zz, rho
  for (std::size_t k = 0; k < nz; ++k)
    for (std::size_t q = 0; q < nxy; ++q) {
      stress[k] -= szz.at(k * nxy + q, zz) * dx * dx / area;
      mass[k] += f.field("density").at(k * nxy + q) * dx * dx / area;
    }
  for (double centre : {2.5 * d, 3.25 * d, 4.0 * d}) {
    const double lo = centre - d, hi = centre + d;
    double slab_stress = 0.0, slab_count = 0.0;
    for (std::size_t k = 0; k < nz; ++k) {
      const double z = s.grid.axes[2].at(static_cast<int>(k));
      if (z < lo - 1e-12 || z > hi + 1e-12) continue;
      const double wgt = (std::abs(z - lo) < 1e-12 || std::abs(z - hi) < 1e-12) ? 0.5 : 1.0;  // trapezoid
      slab_stress += wgt * stress[k] * dz / (hi - lo);
      slab_count += wgt * dz / (hi - lo);
    }
    double weight = 0.0;  // weight above z, averaged over z in [lo, hi]
    for (std::size_t i = 0; i < pk.snap.size(); ++i) {
      const double zi = pk.snap.position[3 * i + 2];
      weight += pk.snap.mass[i] * kG * std::clamp((zi - lo) / (hi - lo), 0.0, 1.0);
    }
    std::printf("  slab %.3f-%.3f m: -<sigma_zz> = %.2f Pa, weight above / area = %.2f Pa\n", lo, hi, slab_stress,
                weight / area);
    EXPECT_NEAR(slab_count, 1.0, 1e-9);
    EXPECT_NEAR(slab_stress / (weight / area), 1.0, 0.02) << "slab centred at " << centre;
  }
  // Pointwise against the coarse-grained weight above (trapezoid in z).
  for (std::size_t k = 0; k < nz; ++k) {
    const double z = s.grid.axes[2].at(static_cast<int>(k));
    if (z < h + 1e-9 || z > pk.top - d) continue;  // within h of the floor its forces are smeared in
    double above = 0.0;
    for (std::size_t m = k; m + 1 < nz; ++m) above += 0.5 * (mass[m] + mass[m + 1]) * dz * kG;
    EXPECT_NEAR(stress[k] / above, 1.0, 3e-3) << "z = " << z;
  }
}

// Issue 3, acceptance 4 (virial): sigma^c integrated over a volume enclosing every contact equals
// -sum f (x) b over the contacts, walls included, to round-off. The grid's Riemann sum is exact
// to round-off for a Gaussian cut so far out (8 w: the jump there is 1e-14 of the peak) on a grid
// of spacing w / 2.
TEST(ContactStress, VirialTheorem) {
  const Packing& pk = packing();
  const double w = kRadius, c = 8.0, h = c * w, dx = w / 2;
  Settings s;
  s.width = w;
  s.cutoff = c;
  s.fields.kinetic_stress = false;
  s.grid = GridSpec::cartesian(Axis::with_spacing(-h, kBox + h, dx), Axis::with_spacing(-h, kBox + h, dx),
                               Axis::with_spacing(-h, pk.top + h, dx));
  const FieldSet f = coarse_grain(s, pk.snap);
  const auto& sc = f.field("contact_stress");
  double got[9] = {}, want[9] = {};
  for (std::size_t q = 0; q < s.grid.size(); ++q)
    for (std::size_t a = 0; a < 9; ++a) got[a] += sc.at(q, a) * dx * dx * dx;
  const auto& pc = pk.snap.pair_contacts;
  for (std::size_t k = 0; k < pc.size(); ++k)
    for (std::size_t a = 0; a < 3; ++a)
      for (std::size_t b = 0; b < 3; ++b) want[3 * a + b] -= pc.force[3 * k + a] * pc.branch[3 * k + b];
  const auto& wc = pk.snap.wall_contacts;
  for (std::size_t k = 0; k < wc.size(); ++k) {
    const auto i = static_cast<std::size_t>(wc.id[k]);
    for (std::size_t a = 0; a < 3; ++a)
      for (std::size_t b = 0; b < 3; ++b)
        want[3 * a + b] -= wc.force[3 * k + a] * (pk.snap.position[3 * i + b] - wc.point[3 * k + b]);
  }
  double scale = 0.0;
  for (double x : want) scale = std::max(scale, std::abs(x));
  for (std::size_t a = 0; a < 9; ++a) EXPECT_NEAR(got[a], want[a], 1e-10 * scale) << "component " << a;
  // The same in the axisymmetric (r, z) plane about the box's centre line: the volume integral of
  // the trace is basis-independent, sum of 2 pi r (rr + theta theta + zz) dr dz (with the
  // Euler-Maclaurin end term at r = 0, see Fields.DensityAndMomentumIntegrateToTotals).
  Settings a = s;
  a.cutoff = 5.0;  // the jump at 5 w is 4e-6 of the peak: the integral is good to ~1e-5
  const double ha = a.cutoff * w;
  a.grid = GridSpec::axisymmetric(Axis::with_spacing(0.0, 0.75 * kBox + ha, w / 4), Axis::with_spacing(-ha, pk.top + ha, dx),
                                  0.5 * kBox, 0.5 * kBox);
  const FieldSet fa = coarse_grain(a, pk.snap);
  const auto& sa = fa.field("contact_stress");
  const auto nr = static_cast<std::size_t>(a.grid.axes[0].n);
  const double dr = w / 4;
  double trace = 0.0;
  for (std::size_t q = 0; q < a.grid.size(); ++q) {
    const double r = fa.grid().point(q).x - a.grid.axis_x;
    const double t = sa.at(q, 0) + sa.at(q, 4) + sa.at(q, 8);
    trace += 2.0 * std::numbers::pi * r * t * dr * dx;
    if (q % nr == 0) trace += dr * dr / 12.0 * 2.0 * std::numbers::pi * t * dx;
  }
  EXPECT_NEAR(trace, want[0] + want[4] + want[8], 1e-5 * std::abs(want[0] + want[4] + want[8]));
}
