#include "hourglass/cg/ring_kinetic.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "hourglass/cg/kernel.hpp"

namespace hourglass::cg {

namespace {

constexpr double pi = std::numbers::pi;
constexpr double kAnglesPerWidth = 8.0;

// j modulo n, in [0, n).
int wrap(int j, int n) {
  const int m = j % n;
  return m < 0 ? m + n : m;
}

}  // namespace

int kinetic_ring_angles(double r, double width) {
  return std::max(8, static_cast<int>(std::ceil(2.0 * pi * r * kAnglesPerWidth / width)));
}

void RingAngles::make(const Axis& r_axis, double width) {
  const auto nr = static_cast<std::size_t>(r_axis.n);
  n.resize(nr);
  off.assign(nr + 1, 0);
  for (std::size_t k = 0; k < nr; ++k) {
    n[k] = kinetic_ring_angles(r_axis.at(static_cast<int>(k)), width);
    off[k + 1] = off[k] + static_cast<std::size_t>(n[k]);
  }
  for (auto* v : {&x, &y, &cs, &sn}) v->resize(off.back());
  for (std::size_t k = 0; k < nr; ++k)
    for (int j = 0; j < n[k]; ++j) {
      const std::size_t q = off[k] + static_cast<std::size_t>(j);
      const double th = 2.0 * pi * j / n[k], r = r_axis.at(static_cast<int>(k));
      cs[q] = std::cos(th);
      sn[q] = std::sin(th);
      x[q] = r * cs[q];
      y[q] = r * sn[q];
    }
}

// The ring of a grain at distance dm from it (meridional) spans |theta - psi| < t_max,
// cos t_max = 1 - (h^2 - dm^2) / (2 r rho).
template <class Kernel>
void ring_kinetic_rows(const Kernel& k, const Axis& r_axis, const Axis& z_axis, const RingAngles& at,
                       const RingParticles& p, const std::vector<std::uint32_t>& items, int z_first, int z_last,
                       double* out, std::size_t stride) {
  const Axis& ar = r_axis;
  const Axis& az = z_axis;
  const double h = k.radius(), h2 = k.radius2();
  const auto nr = static_cast<std::size_t>(ar.n);
  const std::size_t na = at.off[nr];
  const double edge = k.value_continued(h2), inv_w2 = 1.0 / (k.width() * k.width());
  // Per angle point: rho, P (3), sum m v v phi (xx xy xz yy yz zz); channel c at c * na.
  std::vector<double> acc(10 * na), phi_at(static_cast<std::size_t>(*std::max_element(at.n.begin(), at.n.end())));
  for (int kz = z_first; kz <= z_last; ++kz) {
    std::fill(acc.begin(), acc.end(), 0.0);
    const double zk = az.at(kz);
    for (std::uint32_t i : items) {
      const double* x = &p.pos[3 * i];
      const double dz2 = (zk - x[2]) * (zk - x[2]);
      if (dz2 >= h2) continue;
      const double rho = p.rho[i], m = p.mass[i];
      const double* v = &p.vel[3 * i];
      const double mv[10] = {m, m * v[0], m * v[1], m * v[2], m * v[0] * v[0], m * v[0] * v[1],
                             m * v[0] * v[2], m * v[1] * v[1], m * v[1] * v[2], m * v[2] * v[2]};
      // Adds this grain at angles q0 .. q1 - 1 (one run of a ring).
      auto stamp = [&, x0 = x[0], x1 = x[1]](std::size_t q0, std::size_t q1) {
        const double* __restrict ax = at.x.data() + q0;
        const double* __restrict ay = at.y.data() + q0;
        double* __restrict ph = phi_at.data();
        const std::size_t len = q1 - q0;
#pragma omp simd
        for (std::size_t q = 0; q < len; ++q) ph[q] = (ax[q] - x0) * (ax[q] - x0) + (ay[q] - x1) * (ay[q] - x1) + dz2;
        k.values(len, ph, ph);
        double* __restrict a = acc.data() + q0;
        const double m0 = mv[0], m1 = mv[1], m2 = mv[2], m3 = mv[3], m4 = mv[4], m5 = mv[5], m6 = mv[6], m7 = mv[7],
                     m8 = mv[8], m9 = mv[9];
#pragma omp simd
        for (std::size_t q = 0; q < len; ++q) {
          const double phi = ph[q];
          a[q] += m0 * phi;
          a[na + q] += m1 * phi;
          a[2 * na + q] += m2 * phi;
          a[3 * na + q] += m3 * phi;
          a[4 * na + q] += m4 * phi;
          a[5 * na + q] += m5 * phi;
          a[6 * na + q] += m6 * phi;
          a[7 * na + q] += m7 * phi;
          a[8 * na + q] += m8 * phi;
          a[9 * na + q] += m9 * phi;
        }
      };
      int r0, r1;
      ar.indices_within(rho - h, rho + h, r0, r1);
      for (int kr = r0; kr <= r1; ++kr) {
        const auto ukr = static_cast<std::size_t>(kr);
        const double r = ar.at(kr), room = h2 - dz2 - (r - rho) * (r - rho);
        if (room <= 0.0) continue;
        const int n = at.n[ukr];
        const std::size_t off = at.off[ukr];
        const double rr2 = 2.0 * r * rho;
        if (room >= 2.0 * rr2) {  // the whole ring is within reach
          stamp(off, off + static_cast<std::size_t>(n));
          continue;
        }
        // The angles within reach, one more either side for round-off (R^2 < h^2 decides), as
        // at most two runs of the ring's angles.
        const double cos_t = 1.0 - room / rr2, tmax = std::acos(cos_t), per_angle = n / (2.0 * pi);
        const double lo = (p.psi[i] - tmax) * per_angle, hi = (p.psi[i] + tmax) * per_angle;  // in angles
        const int j0 = static_cast<int>(std::floor(lo)) - 1;
        const int len = std::min(n, static_cast<int>(std::ceil(hi)) + 2 - j0);
        const int first = wrap(j0, n);
        stamp(off + static_cast<std::size_t>(first), off + static_cast<std::size_t>(std::min(n, first + len)));
        if (first + len > n) stamp(off, off + static_cast<std::size_t>(first + len - n));
        if (edge == 0.0) continue;
        // The cut's jump (Gaussian): the trapezoid rule's end corrections for an end between two
        // angles (Euler-Maclaurin: B1 and B2 terms, with the kernel and its slope at the cut),
        // added at the first and the last angle inside the arc.
        const double slope = 0.5 * rr2 * std::sqrt(std::max(0.0, 1.0 - cos_t * cos_t)) * inv_w2 / per_angle;
        const int ja = static_cast<int>(std::ceil(lo)), jb = static_cast<int>(std::floor(hi));
        auto add = [&](int j, double weight) {
          double* a = &acc[off + static_cast<std::size_t>(wrap(j, n))];
          for (std::size_t c = 0; c < 10; ++c) a[c * na] += mv[c] * weight;
        };
        if (ja <= jb) {
          const double ua = ja - lo, ub = hi - jb;
          add(ja, edge * (ua - 0.5 + 0.5 * slope * (ua * ua - ua + 1.0 / 6.0)));
          add(jb, edge * (ub - 0.5 + 0.5 * slope * (ub * ub - ub + 1.0 / 6.0)));
        } else {
          // The arc lies between two angles: its integral (Simpson), at the nearer one.
          add(static_cast<int>(std::floor(0.5 * (lo + hi) + 0.5)),
              (hi - lo) * (edge + 2.0 * k.value_continued(dz2 + (r - rho) * (r - rho))) / 3.0);
        }
      }
    }
    for (std::size_t kr = 0; kr < nr; ++kr) {
      double sum[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0};
      for (std::size_t q = at.off[kr]; q < at.off[kr + 1]; ++q) {
        const double rho = acc[q];
        if (!(rho > 0.0)) continue;
        const double px = acc[na + q], py = acc[2 * na + q], pz = acc[3 * na + q];
        // Cartesian sum m v' v' phi at this point (symmetric), then its (r, theta, z) components.
        const double kxx = acc[4 * na + q] - px * px / rho, kxy = acc[5 * na + q] - px * py / rho,
                     kxz = acc[6 * na + q] - px * pz / rho, kyy = acc[7 * na + q] - py * py / rho,
                     kyz = acc[8 * na + q] - py * pz / rho, kzz = acc[9 * na + q] - pz * pz / rho;
        const double c = at.cs[q], s = at.sn[q];
        const double rt = c * s * (kyy - kxx) + (c * c - s * s) * kxy;
        sum[0] += c * c * kxx + 2.0 * c * s * kxy + s * s * kyy;
        sum[1] += rt;
        sum[2] += c * kxz + s * kyz;
        sum[4] += s * s * kxx - 2.0 * c * s * kxy + c * c * kyy;
        sum[5] += -s * kxz + c * kyz;
        sum[8] += kzz;
      }
      sum[3] = sum[1];
      sum[6] = sum[2];
      sum[7] = sum[5];
      double* o = &out[(kr + nr * static_cast<std::size_t>(kz)) * stride];
      const double inv_n = 1.0 / at.n[kr];
      for (int c = 0; c < 9; ++c) o[c] = -sum[c] * inv_n;
    }
  }
}

template void ring_kinetic_rows<GaussianKernel>(const GaussianKernel&, const Axis&, const Axis&, const RingAngles&,
                                                const RingParticles&, const std::vector<std::uint32_t>&, int, int,
                                                double*, std::size_t);
template void ring_kinetic_rows<LucyKernel>(const LucyKernel&, const Axis&, const Axis&, const RingAngles&,
                                            const RingParticles&, const std::vector<std::uint32_t>&, int, int, double*,
                                            std::size_t);

}  // namespace hourglass::cg
