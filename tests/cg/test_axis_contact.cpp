// The axisymmetric contact integral for contacts that graze a ring's reach (issue 23): both ends
// of the branch just outside the kernel's cut-off, the branch itself passing inside it between
// the engine's samples, at r = 0 and off the axis. Reference: a brute-force double integral over
// the branch and the ring, written independently of the engine.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <numbers>
#include <vector>

#include "cg_test_util.hpp"
#include "hourglass/cg/accumulator.hpp"
#include "hourglass/cg/kernel.hpp"
#include "hourglass/cg/quadrature.hpp"

using namespace hourglass;
using namespace hourglass::cg;

namespace {

constexpr double pi = std::numbers::pi;
using Tensor = std::array<double, 9>;

struct Contact {
  Vec3 a, b;  // branch from a (grain i) to b (grain j)
  Vec3 f;     // force on i
};

// sigma^c of one contact at the ring (r, zf) in the (r, theta, z) basis:
//   -(1 / 2 pi) int_0^1 ds int dt phi(R(s, t)) E(t) T E(t)^T,  T = f (x) (a - b),
// the inner integral over the exact arc of the ring inside the cut-off (Gauss-Legendre, where
// the integrand is smooth), the outer one adaptive, split where the arc appears or becomes the
// whole ring (found by 4096 samples and bisection) with a square-root map at those ends.
Tensor brute_force(const GaussianKernel& k, const Contact& c, double r, double zf) {
  const Vec3 d = c.b - c.a, br = c.a - c.b;
  double T[9];
  for (int u = 0; u < 3; ++u)
    for (int v = 0; v < 3; ++v) T[3 * u + v] = c.f[u] * br[v];
  const double h2 = k.radius2();
  auto point = [&](double s) { return c.a + s * d; };
  auto meridional = [&](double s, double& rho, double& psi, double& dm2) {
    const Vec3 p = point(s);
    rho = std::hypot(p.x, p.y);
    psi = std::atan2(p.y, p.x);
    dm2 = (rho - r) * (rho - r) + (p.z - zf) * (p.z - zf);
  };
  const auto& inner = gauss_legendre(48);
  auto integrand = [&](double s, Tensor& out) {
    out.fill(0.0);
    double rho, psi, dm2;
    meridional(s, rho, psi, dm2);
    if (dm2 >= h2) return;
    const double rr = r * rho, room = h2 - dm2;  // R^2 = dm2 + 2 r rho (1 - cos t) < h2
    const double tmax = 2.0 * rr <= 0.25 * room ? pi : std::acos(std::max(-1.0, 1.0 - room / (2.0 * rr)));
    for (std::size_t q = 0; q < inner.x.size(); ++q) {
      const double t = -tmax + 2.0 * tmax * inner.x[q], wt = 2.0 * tmax * inner.w[q] / (2.0 * pi);
      const double phi = k.value(std::min(dm2 + 2.0 * rr * (1.0 - std::cos(t)), 0.999999999999 * h2));
      const double th = psi + t, cs = std::cos(th), sn = std::sin(th);
      const double e[3][3] = {{cs, sn, 0.0}, {-sn, cs, 0.0}, {0.0, 0.0, 1.0}};
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) {
          double sum = 0.0;
          for (int u = 0; u < 3; ++u)
            for (int v = 0; v < 3; ++v) sum += e[a][u] * T[3 * u + v] * e[b][v];
          out[static_cast<std::size_t>(3 * a + b)] -= wt * phi * sum;
        }
    }
  };
  // Edges: where the ring's nearest point (g) or farthest point (f) is at distance h.
  auto g_of = [&](double s, double sign) {
    const Vec3 p = point(s);
    const double rho = std::hypot(p.x, p.y);
    return (rho + sign * r) * (rho + sign * r) + (p.z - zf) * (p.z - zf) - h2;
  };
  std::vector<double> edges{0.0, 1.0};
  std::vector<bool> is_edge{false, false};
  const int n_samples = 4096;
  for (double sign : {-1.0, 1.0})
    for (int q = 0; q < n_samples; ++q) {
      double lo = static_cast<double>(q) / n_samples, hi = static_cast<double>(q + 1) / n_samples;
      if ((g_of(lo, sign) < 0.0) == (g_of(hi, sign) < 0.0)) continue;
      const bool lo_neg = g_of(lo, sign) < 0.0;
      for (int it = 0; it < 80; ++it) {
        const double mid = 0.5 * (lo + hi);
        ((g_of(mid, sign) < 0.0) == lo_neg ? lo : hi) = mid;
      }
      edges.push_back(0.5 * (lo + hi));
      is_edge.push_back(true);
    }
  // The closest approach to the axis, where the azimuth turns fastest: a break point too.
  const double lxy2 = d.x * d.x + d.y * d.y;
  if (lxy2 > 0.0) {
    const double sc = -(c.a.x * d.x + c.a.y * d.y) / lxy2;
    if (sc > 0.0 && sc < 1.0) edges.push_back(sc), is_edge.push_back(false);
  }
  std::vector<std::size_t> order(edges.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](std::size_t x, std::size_t y) { return edges[x] < edges[y]; });
  const auto& rule = gauss_legendre(10);
  // Adaptive Gauss-Legendre over u in [u0, u1] of piece [s0, s1], map s(u) with s'(u).
  std::function<void(const std::function<double(double, double&)>&, double, double, const Tensor&, int, Tensor&)> adapt;
  auto panel = [&](const std::function<double(double, double&)>& map, double u0, double u1, Tensor& out) {
    out.fill(0.0);
    Tensor v;
    for (std::size_t q = 0; q < rule.x.size(); ++q) {
      double jac = 0.0;
      const double s = map(u0 + (u1 - u0) * rule.x[q], jac);
      integrand(s, v);
      for (std::size_t i = 0; i < 9; ++i) out[i] += (u1 - u0) * rule.w[q] * jac * v[i];
    }
  };
  adapt = [&](const std::function<double(double, double&)>& map, double u0, double u1, const Tensor& whole, int depth,
              Tensor& out) {
    const double um = 0.5 * (u0 + u1);
    Tensor left, right;
    panel(map, u0, um, left);
    panel(map, um, u1, right);
    double diff = 0.0;
    for (std::size_t i = 0; i < 9; ++i) diff = std::max(diff, std::abs(left[i] + right[i] - whole[i]));
    if (diff < 1e-13 || depth > 40) {
      for (std::size_t i = 0; i < 9; ++i) out[i] += left[i] + right[i];
      return;
    }
    adapt(map, u0, um, left, depth + 1, out);
    adapt(map, um, u1, right, depth + 1, out);
  };
  Tensor total{};
  for (std::size_t i = 0; i + 1 < order.size(); ++i) {
    const double s0 = edges[order[i]], s1 = edges[order[i + 1]];
    if (!(s1 > s0)) continue;
    const bool e0 = is_edge[order[i]], e1 = is_edge[order[i + 1]];
    const double span = s1 - s0;
    const std::function<double(double, double&)> map = [=](double u, double& jac) {
      if (e0 && e1) return jac = span * 6.0 * u * (1.0 - u), s0 + span * u * u * (3.0 - 2.0 * u);
      if (e0) return jac = span * 2.0 * u, s0 + span * u * u;
      if (e1) return jac = span * 2.0 * (1.0 - u), s1 - span * (1.0 - u) * (1.0 - u);
      return jac = span, s0 + span * u;
    };
    // Start from 8 panels so that no feature hides between the first estimates.
    for (int p = 0; p < 8; ++p) {
      Tensor whole;
      panel(map, p / 8.0, (p + 1) / 8.0, whole);
      adapt(map, p / 8.0, (p + 1) / 8.0, whole, 0, total);
    }
  }
  return total;
}

Snapshot snapshot_of(const std::vector<Contact>& contacts) {
  Snapshot s;
  s.has_contacts = true;
  std::int64_t id = 1;
  for (const Contact& c : contacts) {
    cgtest::add_particle(s, id, c.a.x, c.a.y, c.a.z, 0, 0, 0, 0.5, 1.0);
    cgtest::add_particle(s, id + 1, c.b.x, c.b.y, c.b.z, 0, 0, 0, 0.5, 1.0);
    const Vec3 br = c.a - c.b;
    s.pair_contacts.i.push_back(id);
    s.pair_contacts.j.push_back(id + 1);
    s.pair_contacts.branch.insert(s.pair_contacts.branch.end(), {br.x, br.y, br.z});
    s.pair_contacts.force.insert(s.pair_contacts.force.end(), {c.f.x, c.f.y, c.f.z});
    id += 2;
  }
  return s;
}

struct Grazing {
  Contact contact;
  double r, z;  // the grazed ring
};

// Grazing contacts (w = 1, cut at 3): each branch's ends lie at 3.09-3.13 from a grid node's
// ring, its closest point at 2.99, and the engine's samples (every 1/3 of the branch) beyond 3.
std::vector<Grazing> grazing_contacts() {
  std::vector<Grazing> cs;
  // 1. Across the axis region, horizontal, 0.05 from the axis, grazing the node (0, 0).
  const double zb = std::sqrt(2.99 * 2.99 - 0.05 * 0.05);
  cs.push_back({{{-0.9, 0.05, zb}, {0.9, 0.05, zb}, {0.3, -1.1, 2.0}}, 0.0, 0.0});
  // 2. Radial, at azimuth 0.7, grazing the ring r = 2 at z = 0 from above.
  const Vec3 e{std::cos(0.7), std::sin(0.7), 0.0};
  cs.push_back({{1.1 * e + Vec3{0, 0, 2.99}, 2.9 * e + Vec3{0, 0, 2.99}, {-0.7, 0.4, 1.3}}, 2.0, 0.0});
  // 3. Through the axis itself (closest approach 0), slightly tilted, grazing the node (0, 4.5)
  //    from below (closest point 2.994, samples 3.002 and 3.015).
  cs.push_back({{{-0.6, -0.6, 4.5 - 2.995 + 0.02}, {0.6, 0.6, 4.5 - 2.995 - 0.02}, {1.0, 0.5, -0.8}}, 0.0, 4.5});
  return cs;
}

}  // namespace

// The geometry is what the test claims: both ends outside the cut-off of the grazed ring, the
// closest point inside, every sample of the engine (s = 0, 1/3, 2/3, 1) outside.
TEST(AxisContact, GrazingGeometryIsAsDescribed) {
  for (const Grazing& g : grazing_contacts()) {
    const Contact& c = g.contact;
    auto dm = [&](double s) {
      const Vec3 p = c.a + s * (c.b - c.a);
      return std::hypot(std::hypot(p.x, p.y) - g.r, p.z - g.z);
    };
    double closest = 1e9;
    for (int q = 0; q <= 10000; ++q) closest = std::min(closest, dm(q / 10000.0));
    EXPECT_LT(closest, 3.0) << g.r << " " << g.z;
    EXPECT_GT(closest, 2.95) << g.r << " " << g.z;
    for (double s : {0.0, 1.0 / 3.0, 2.0 / 3.0, 1.0}) EXPECT_GT(dm(s), 3.0) << g.r << " " << g.z << " s = " << s;
    EXPECT_LT(dm(0.0), 3.2);
    EXPECT_LT(dm(1.0), 3.2);
    EXPECT_EQ(static_cast<int>(std::ceil(4.0 * norm(c.b - c.a) / 3.0)), 3);  // the engine's sample count
  }
}

// Issue 23's acceptance: each contact alone, on a grid through its grazed ring (spacing w / 4),
// against the brute-force integral, relative to the field's maximum over nodes and components.
// At the grazed ring the field is 6e-4-4e-3 of the maximum: the engine dropped it before.
TEST(AxisContact, GrazingContactsMatchBruteForce) {
  Settings s;
  s.width = 1.0;
  s.cutoff = 3.0;
  s.fields.momentum = false;
  s.fields.kinetic_stress = false;
  s.grid = GridSpec::axisymmetric(Axis{0.0, 4.0, 17}, Axis{-0.5, 6.5, 29});
  const GaussianKernel k(1.0, 3.0, 3);
  for (const Grazing& g : grazing_contacts()) {
    const Snapshot snap = snapshot_of({g.contact});
    std::vector<Tensor> ref(s.grid.size());
    double scale = 0.0, grazed = -1.0;
    std::size_t grazed_node = 0;
    for (std::size_t q = 0; q < s.grid.size(); ++q) {
      const Vec3 p = s.grid.point(q);
      ref[q] = brute_force(k, g.contact, p.x, p.z);
      for (double x : ref[q]) scale = std::max(scale, std::abs(x));
      if (std::abs(p.x - g.r) < 1e-12 && std::abs(p.z - g.z) < 1e-12) {
        grazed_node = q;
        for (double x : ref[q]) grazed = std::max(grazed, std::abs(x));
      }
    }
    ASSERT_GE(grazed, 0.0) << "the grazed ring is a grid node";
    EXPECT_GT(grazed, 1e-4 * scale);
    for (int order : {6, 16}) {
      s.segment_order = order;
      const FieldSet f = coarse_grain(s, snap);
      const auto& sc = f.field("contact_stress");
      double worst = 0.0, at_grazed = 0.0;
      for (std::size_t q = 0; q < s.grid.size(); ++q)
        for (std::size_t i = 0; i < 9; ++i) {
          const double diff = std::abs(sc.at(q, i) - ref[q][i]) / scale;
          worst = std::max(worst, diff);
          if (q == grazed_node) at_grazed = std::max(at_grazed, diff);
        }
      std::printf("  ring (%g, %g), order %2d: worst |engine - brute force| / max = %.2e, at the grazed ring %.2e "
                  "(its field: %.2e of max)\n", g.r, g.z, order, worst, at_grazed, grazed / scale);
      // At the grazed ring (measured 1.2e-9-8.9e-8 at order 6, <= 2.2e-9 at 16).
      EXPECT_LT(at_grazed, 1e-6) << "ring (" << g.r << ", " << g.z << "), segment_order " << order;
      // Order 16: the integral itself, to 1e-6 everywhere (measured 0.3-3.5e-7). The default
      // order 6 lowers the order on faint pieces (docs/cg.md): measured 1.4e-6-1.6e-4 elsewhere.
      EXPECT_LT(worst, order == 16 ? 1e-6 : 3e-4) << "ring (" << g.r << ", " << g.z << "), segment_order " << order;
    }
  }
}
