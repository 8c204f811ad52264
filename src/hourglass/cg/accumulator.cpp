// The coarse-graining engine. One code path per grid geometry, each a template over the kernel:
// particles and contacts are "stamped" onto the grid points within the kernel's reach.
//
// Determinism: the grid is cut into slabs along its slowest axis; a slab is filled by one thread
// from the particles and contacts that reach it, in their snapshot order. Every field point thus
// sums its contributions in the same order whatever the number of threads or slabs, so results
// are bit-identical across thread counts. Points grids gather per point through a cell list,
// again in a fixed order.
#include "hourglass/cg/accumulator.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <unordered_map>

#include <fmt/format.h>
#include <omp.h>

#include "hourglass/cg/quadrature.hpp"
#include "hourglass/cg/ring_kinetic.hpp"
#include "hourglass/core/error.hpp"

namespace hourglass::cg {

namespace {

constexpr double pi = std::numbers::pi;


// Per-point channels of one snapshot's sums.
struct Layout {
  int vd = 3;                      // vector components
  int rho = 0, vol = 1, mom = 2;   // offsets
  int mvv = 0, sc = 0, kin = 0;    // sum m v v phi, contact stress, kinetic stress of the snapshot
  int nraw = 0;                    // (kin: from the others per point, or by the axisymmetric engine)
  explicit Layout(int vdim) : vd(vdim) {
    mvv = mom + vd;
    sc = mvv + vd * vd;
    kin = sc + vd * vd;
    nraw = kin + vd * vd;
  }
};

// Items in the grid's frame: 3-vectors (axisymmetric: relative to the axis; planar: (u, v, 0)).
// Contacts whose segment cannot reach the grid are left out. The arrays only grow: once warm, a
// stream of snapshots neither reallocates nor refills them.
struct Prepared {
  std::vector<double> pos, vel, mass, volume;  // particles
  std::vector<double> ca, cb, ct;              // contacts: start, end (3 each), tensor f (x) b (9)
  std::size_t n_contacts = 0;
  std::size_t np() const { return mass.size(); }
  std::size_t nc() const { return n_contacts; }
};

inline double radial(double x, double y) { return std::sqrt(x * x + y * y); }

// The azimuthal average, in the field point's (r, theta, z) basis, of a tensor given in the
// source point's (R, Psi, z) basis: see RingMoments.
inline void ring_tensor(const double* t, const RingMoments& j, double weight, double* out) {
  const double a = 0.5 * (j.m0 + j.m2) * weight, b = 0.5 * (j.m0 - j.m2) * weight;
  const double j1 = j.m1 * weight, j0 = j.m0 * weight;
  out[0] += t[0] * a + t[4] * b;  // rr
  out[1] += t[1] * a - t[3] * b;  // r theta
  out[2] += t[2] * j1;            // rz
  out[3] += t[3] * a - t[1] * b;  // theta r
  out[4] += t[0] * b + t[4] * a;  // theta theta
  out[5] += t[5] * j1;            // theta z
  out[6] += t[6] * j1;            // zr
  out[7] += t[7] * j1;            // z theta
  out[8] += t[8] * j0;            // zz
}

// A Cartesian tensor in the cylindrical basis at azimuth (c = cos, s = sin).
inline void to_cylindrical(const double* t, double c, double s, double* o) {
  const double ter0 = t[0] * c + t[1] * s, ter1 = t[3] * c + t[4] * s, ter2 = t[6] * c + t[7] * s;
  const double tep0 = -t[0] * s + t[1] * c, tep1 = -t[3] * s + t[4] * c, tep2 = -t[6] * s + t[7] * c;
  o[0] = c * ter0 + s * ter1;   // RR
  o[1] = c * tep0 + s * tep1;   // R Psi
  o[2] = c * t[2] + s * t[5];   // Rz
  o[3] = -s * ter0 + c * ter1;  // Psi R
  o[4] = -s * tep0 + c * tep1;  // Psi Psi
  o[5] = -s * t[2] + c * t[5];  // Psi z
  o[6] = ter2;                  // zR
  o[7] = tep2;                  // z Psi
  o[8] = t[8];                  // zz
}

struct Slabs {
  int count = 1;
  std::vector<int> begin;                        // first slow index of each slab; begin[count] = n
  std::vector<std::vector<std::uint32_t>> particles, contacts;
  int slab_of(int k) const {
    // begin is increasing; slabs are few, a linear probe from the estimate is enough.
    int s = static_cast<int>(std::upper_bound(begin.begin(), begin.end(), k) - begin.begin()) - 1;
    return std::clamp(s, 0, count - 1);
  }
  void make(int n_slow, int n_slabs) {
    count = std::max(1, std::min(n_slow, n_slabs));
    begin.resize(static_cast<std::size_t>(count) + 1);
    for (int s = 0; s <= count; ++s)
      begin[static_cast<std::size_t>(s)] = static_cast<int>(static_cast<long long>(n_slow) * s / count);
    particles.resize(static_cast<std::size_t>(count));
    contacts.resize(static_cast<std::size_t>(count));
    for (auto& l : particles) l.clear();
    for (auto& l : contacts) l.clear();
  }
  void put(std::vector<std::vector<std::uint32_t>>& lists, std::size_t item, int k_first, int k_last) {
    if (k_first > k_last) return;
    const int s0 = slab_of(k_first), s1 = slab_of(k_last);
    for (int s = s0; s <= s1; ++s) lists[static_cast<std::size_t>(s)].push_back(static_cast<std::uint32_t>(item));
  }
};

// The engine's per-snapshot work arrays, kept between snapshots for the same reason.
struct Scratch {
  std::vector<double> rho_p, psi_p, c_rmin, c_rmax;
  RingAngles angles;
  Slabs slabs;
  std::vector<std::vector<double>> slab_stress;  // per slab: contact stress of its buffer rows
};

// ---- the engine, per grid geometry --------------------------------------------------------------

template <class Kernel>
class Engine {
 public:
  Engine(const Settings& s, const Kernel& k, const Layout& lay) : s_(s), k_(k), lay_(lay) {}

  void run(const Prepared& p, Scratch& scratch, std::vector<double>& raw, int threads) const {
    switch (s_.grid.kind) {
      case GridKind::cartesian: regular<3>(p, raw, threads); break;
      case GridKind::planar: regular<2>(p, raw, threads); break;
      case GridKind::axisymmetric: axisymmetric(p, scratch, raw, threads); break;
      default: points(p, raw, threads); break;
    }
  }

 private:
  const Settings& s_;
  const Kernel& k_;
  const Layout& lay_;

  void stamp_particle_cartesian(const Prepared& p, std::size_t i, double phi, double* out, int vd) const {
    const double m = p.mass[i];
    out[lay_.rho] += m * phi;
    out[lay_.vol] += p.volume[i] * phi;
    const double* v = &p.vel[3 * i];
    for (int a = 0; a < vd; ++a) {
      const double mva = m * v[a] * phi;
      out[lay_.mom + a] += mva;
      for (int b = 0; b < vd; ++b) out[lay_.mvv + a * vd + b] += mva * v[b];
    }
  }

  // Cartesian (D = 3) and planar (D = 2) regular grids.
  template <int D>
  void regular(const Prepared& p, std::vector<double>& raw, int threads) const {
    const auto& ax = s_.grid.axes;
    const int slow = D - 1;
    const double h = k_.radius(), h2 = k_.radius2();
    Slabs slabs;
    slabs.make(ax[slow].n, 4 * threads);
    for (std::size_t i = 0; i < p.np(); ++i) {
      const double* x = &p.pos[3 * i];
      bool inside = true;
      int f = 0, l = 0;
      for (int a = 0; a < D; ++a) {
        ax[static_cast<std::size_t>(a)].indices_within(x[a] - h, x[a] + h, f, l);
        if (f > l) inside = false;
      }
      if (!inside) continue;
      ax[slow].indices_within(x[slow] - h, x[slow] + h, f, l);
      slabs.put(slabs.particles, i, f, l);
    }
    const bool contacts = s_.fields.contact_stress;
    if (contacts) {
      for (std::size_t c = 0; c < p.nc(); ++c) {
        const double* a = &p.ca[3 * c];
        const double* b = &p.cb[3 * c];
        bool inside = true;
        int f = 0, l = 0;
        for (int d = 0; d < D; ++d) {
          ax[static_cast<std::size_t>(d)].indices_within(std::min(a[d], b[d]) - h, std::max(a[d], b[d]) + h, f, l);
          if (f > l) inside = false;
        }
        if (!inside) continue;
        ax[slow].indices_within(std::min(a[slow], b[slow]) - h, std::max(a[slow], b[slow]) + h, f, l);
        slabs.put(slabs.contacts, c, f, l);
      }
    }
    const int nraw = lay_.nraw, vd = lay_.vd;
    const std::size_t n0 = static_cast<std::size_t>(ax[0].n), n1 = static_cast<std::size_t>(ax[1].n);
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
    for (int sl = 0; sl < slabs.count; ++sl) {
      const int k_begin = slabs.begin[static_cast<std::size_t>(sl)], k_end = slabs.begin[static_cast<std::size_t>(sl) + 1] - 1;
      int lo[3], hi[3];
      for (std::uint32_t i : slabs.particles[static_cast<std::size_t>(sl)]) {
        const double* x = &p.pos[3 * i];
        for (int a = 0; a < D; ++a) ax[static_cast<std::size_t>(a)].indices_within(x[a] - h, x[a] + h, lo[a], hi[a]);
        lo[slow] = std::max(lo[slow], k_begin);
        hi[slow] = std::min(hi[slow], k_end);
        if constexpr (D == 3) {
          for (int k = lo[2]; k <= hi[2]; ++k) {
            const double dz = ax[2].at(k) - x[2], dz2 = dz * dz;
            for (int j = lo[1]; j <= hi[1]; ++j) {
              const double dy = ax[1].at(j) - x[1], dyz2 = dz2 + dy * dy;
              if (dyz2 >= h2) continue;
              for (int m = lo[0]; m <= hi[0]; ++m) {
                const double dx = ax[0].at(m) - x[0], r2 = dyz2 + dx * dx;
                if (r2 >= h2) continue;
                const std::size_t idx = static_cast<std::size_t>(m) + n0 * (static_cast<std::size_t>(j) + n1 * static_cast<std::size_t>(k));
                stamp_particle_cartesian(p, i, k_.value(r2), &raw[idx * static_cast<std::size_t>(nraw)], vd);
              }
            }
          }
        } else {
          for (int j = lo[1]; j <= hi[1]; ++j) {
            const double dv = ax[1].at(j) - x[1], dv2 = dv * dv;
            for (int m = lo[0]; m <= hi[0]; ++m) {
              const double du = ax[0].at(m) - x[0], r2 = dv2 + du * du;
              if (r2 >= h2) continue;
              const std::size_t idx = static_cast<std::size_t>(m) + n0 * static_cast<std::size_t>(j);
              stamp_particle_cartesian(p, i, k_.value(r2), &raw[idx * static_cast<std::size_t>(nraw)], vd);
            }
          }
        }
      }
      if (!contacts) continue;
      for (std::uint32_t c : slabs.contacts[static_cast<std::size_t>(sl)]) {
        const double* a = &p.ca[3 * c];
        const double* b = &p.cb[3 * c];
        const double* t = &p.ct[9 * c];
        double d[3] = {b[0] - a[0], b[1] - a[1], D == 3 ? b[2] - a[2] : 0.0};
        const double l2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
        for (int q = 0; q < D; ++q)
          ax[static_cast<std::size_t>(q)].indices_within(std::min(a[q], b[q]) - h, std::max(a[q], b[q]) + h, lo[q], hi[q]);
        lo[slow] = std::max(lo[slow], k_begin);
        hi[slow] = std::min(hi[slow], k_end);
        const int k_lo = D == 3 ? lo[2] : 0, k_hi = D == 3 ? hi[2] : 0;
        for (int k = k_lo; k <= k_hi; ++k) {
          const double qz = D == 3 ? ax[2].at(k) - a[2] : 0.0;
          for (int j = lo[1]; j <= hi[1]; ++j) {
            const double qy = ax[1].at(j) - a[1];
            for (int m = lo[0]; m <= hi[0]; ++m) {
              const double qx = ax[0].at(m) - a[0];
              const double qd = qx * d[0] + qy * d[1] + qz * d[2];
              const double q2 = qx * qx + qy * qy + qz * qz;
              const double w = k_.segment(qd, q2, l2);
              if (w == 0.0) continue;
              const std::size_t idx = static_cast<std::size_t>(m) + n0 * (static_cast<std::size_t>(j) + n1 * static_cast<std::size_t>(k));
              double* out = &raw[idx * static_cast<std::size_t>(nraw) + static_cast<std::size_t>(lay_.sc)];
              for (int u = 0; u < D; ++u)
                for (int v = 0; v < D; ++v) out[u * D + v] -= t[u * 3 + v] * w;
            }
          }
        }
      }
    }
  }

  // ---- axisymmetric ------------------------------------------------------------------------

  struct Node {
    double rho, z, weight;
    double t[9];  // tensor in the cylindrical basis at the node's azimuth
  };

  static Node node_at(const double* a, const double* d, const double* t, double s, double weight) {
    Node n;
    const double x = a[0] + s * d[0], y = a[1] + s * d[1];
    n.z = a[2] + s * d[2];
    n.rho = std::sqrt(x * x + y * y);
    const double c = n.rho > 0.0 ? x / n.rho : 1.0, sn = n.rho > 0.0 ? y / n.rho : 0.0;
    to_cylindrical(t, c, sn, n.t);
    n.weight = weight;
    return n;
  }

  // The exact contact integral on rings works with the contact's Cartesian tensor T = f (x) b,
  // which is constant along the branch: the azimuthal average of T seen from the field point's
  // (r, theta, z) basis only needs, per ring, five sums over the points of the branch, with psi a
  // point's azimuth and w its quadrature weight (see RingMoments):
  //   s0 = sum w m0, c1 / s1 = sum w m1 cos / sin psi, c2 / s2 = sum w m2 cos / sin 2 psi,
  // instead of rotating T into every point's basis (to_cylindrical, ring_tensor).
  struct RingSums {
    double s0 = 0.0, c1 = 0.0, s1 = 0.0, c2 = 0.0, s2 = 0.0;
  };
  // Points of a branch (SoA): meridional position and the weights of the five sums.
  struct BranchNodes {
    int n = 0;
    std::vector<double> rho, z, w, wc1, ws1, wc2, ws2;
    void set(const double* a, const double* d, int count, const double* s, const double* weight) {
      n = count;
      if (rho.size() < static_cast<std::size_t>(n))
        for (auto* v : {&rho, &z, &w, &wc1, &ws1, &wc2, &ws2}) v->resize(static_cast<std::size_t>(n));
      double *prho = rho.data(), *pz = z.data(), *pw = w.data(), *pc1 = wc1.data(), *ps1 = ws1.data(),
             *pc2 = wc2.data(), *ps2 = ws2.data();
#pragma omp simd
      for (int q = 0; q < n; ++q) {
        const double x = a[0] + s[q] * d[0], y = a[1] + s[q] * d[1];
        pz[q] = a[2] + s[q] * d[2];
        const double r2 = x * x + y * y;
        prho[q] = std::sqrt(r2);
        const double inv = r2 > 0.0 ? 1.0 / prho[q] : 0.0;
        const double c = r2 > 0.0 ? x * inv : 1.0, sn = y * inv;
        pw[q] = weight[q];
        pc1[q] = weight[q] * c;
        ps1[q] = weight[q] * sn;
        pc2[q] = weight[q] * (c - sn) * (c + sn);
        ps2[q] = weight[q] * 2.0 * c * sn;
      }
    }
    // The five sums of points first .. first + count - 1, with m0..m2 their ring moments.
    RingSums sums(std::size_t first, std::size_t count, const double* m0, const double* m1, const double* m2) const {
      RingSums acc;
      for (std::size_t i = 0; i < count; ++i) {
        const std::size_t q = first + i;
        acc.s0 += w[q] * m0[i];
        acc.c1 += wc1[q] * m1[i];
        acc.s1 += ws1[q] * m1[i];
        acc.c2 += wc2[q] * m2[i];
        acc.s2 += ws2[q] * m2[i];
      }
      return acc;
    }
  };
  // Where the integrand along a branch varies faster than on the paper's branch of length 2w
  // (w = r_p), one Gauss rule over [0, 1] is not enough: panels no longer than 2.2w (at most 8;
  // the 10 % keeps a contact's branch of 2.00-2.02 r_p in one panel);
  // and for a branch that passes the axis closer than its horizontal length, where its points'
  // azimuth turns fastest, cuts at the closest approach s_c and at s_c +- e 3^k, e the distance
  // of closest approach over the horizontal length (at least 1e-4). Returns the sorted interior
  // cuts; the fixed rule is composite over them and every piece is cut at them too.
  static int branch_cuts(const double* a, const double* d, double len, double width, double* cuts) {
    int n = 0;
    const int panels = std::min(8, std::max(1, static_cast<int>(std::ceil(len / (2.0 * width) - 0.1))));
    for (int k = 1; k < panels; ++k) cuts[n++] = static_cast<double>(k) / panels;
    const double lxy2 = d[0] * d[0] + d[1] * d[1];
    if (lxy2 > 0.0) {
      const double sc = -(a[0] * d[0] + a[1] * d[1]) / lxy2;
      const double e = radial(a[0] + sc * d[0], a[1] + sc * d[1]) / std::sqrt(lxy2);
      if (sc > 0.0 && sc < 1.0 && e < 0.5) {
        cuts[n++] = sc;
        for (double t = std::max(e, 1e-4); sc - t > 0.0 || sc + t < 1.0; t *= 3.0) {
          if (sc - t > 0.0) cuts[n++] = sc - t;
          if (sc + t < 1.0) cuts[n++] = sc + t;
        }
      }
    }
    std::sort(cuts, cuts + n);
    return n;
  }
  static constexpr int kMaxCuts = 40;  // 7 panel cuts + 1 + 2 x 9 graded ones
  // out -= the ring average of T (Cartesian, component ab = t[3a + b]) in the (r, theta, z) basis.
  // With T's components in the basis at azimuth alpha written as trigonometric polynomials of
  // degree <= 2 in alpha, the averages of cos(n alpha), sin(n alpha) are the sums above.
  static void subtract_ring_tensor(const double* t, const RingSums& q, double* out) {
    const double iso = 0.5 * (t[0] + t[4]), dev = 0.5 * (t[0] - t[4]);
    const double sym = 0.5 * (t[1] + t[3]), asym = 0.5 * (t[1] - t[3]);
    const double rot2 = dev * q.c2 + sym * q.s2, shear2 = sym * q.c2 - dev * q.s2;
    out[0] -= iso * q.s0 + rot2;                // rr
    out[1] -= asym * q.s0 + shear2;             // r theta
    out[2] -= t[2] * q.c1 + t[5] * q.s1;        // rz
    out[3] -= -asym * q.s0 + shear2;            // theta r
    out[4] -= iso * q.s0 - rot2;                // theta theta
    out[5] -= -t[2] * q.s1 + t[5] * q.c1;       // theta z
    out[6] -= t[6] * q.c1 + t[7] * q.s1;        // zr
    out[7] -= -t[6] * q.s1 + t[7] * q.c1;       // z theta
    out[8] -= t[8] * q.s0;                      // zz
  }

  void axisymmetric(const Prepared& p, Scratch& scratch, std::vector<double>& raw, int threads) const {
    const Axis& ar = s_.grid.axes[0];
    const Axis& az = s_.grid.axes[1];
    const double h = k_.radius(), h2 = k_.radius2();
    const double r_lo = ar.lo - h, r_hi = ar.hi + h;
    // Slabs of grid rows: a fixed partition, independent of the thread count, filled in parallel
    // (dynamic scheduling: slabs of a few rows balance the load even when one core runs slower).
    // A particle is stamped by every slab it reaches, onto that slab's rows of raw. A contact is
    // set up once, by the slab that holds its midpoint, onto the slab's own buffer of contact
    // stress, which covers the slab's rows and the `margin` rows either side that its contacts can
    // reach; the buffers are added into raw in slab order afterwards. Every field point thus sums
    // its contributions in the same order on any number of threads.
    const bool contacts = s_.fields.contact_stress;
    // Radial extent of each contact segment: nearest approach to the axis, farthest endpoint.
    std::vector<double>& c_rmin = scratch.c_rmin;
    std::vector<double>& c_rmax = scratch.c_rmax;
    if (contacts && c_rmin.size() < p.nc()) {
      c_rmin.resize(p.nc());
      c_rmax.resize(p.nc());
    }
    double half_dz_max = 0.0;
    if (contacts)
      for (std::size_t c = 0; c < p.nc(); ++c) {
        const double* a = &p.ca[3 * c];
        const double* b = &p.cb[3 * c];
        const double dx = b[0] - a[0], dy = b[1] - a[1];
        const double dd = dx * dx + dy * dy;
        const double s = dd > 0.0 ? std::clamp(-(a[0] * dx + a[1] * dy) / dd, 0.0, 1.0) : 0.0;
        c_rmin[c] = radial(a[0] + s * dx, a[1] + s * dy);
        c_rmax[c] = std::max(radial(a[0], a[1]), radial(b[0], b[1]));
        half_dz_max = std::max(half_dz_max, 0.5 * std::abs(b[2] - a[2]));
      }
    const double dz_row = az.spacing();
    const int margin = dz_row > 0.0 ? static_cast<int>(std::ceil((h + half_dz_max) / dz_row)) + 1 : 0;
    Slabs& slabs = scratch.slabs;
    slabs.make(az.n, (az.n + std::max(4, margin) - 1) / std::max(4, margin));
    std::vector<double>& rho_p = scratch.rho_p;
    std::vector<double>& psi_p = scratch.psi_p;
    const bool ring_kinetic = s_.fields.kinetic_stress && s_.axisymmetric_kinetic == AxisymmetricKinetic::exact;
    if (ring_kinetic && scratch.angles.n.size() != static_cast<std::size_t>(ar.n)) scratch.angles.make(ar, k_.width());
    if (rho_p.size() < p.np()) rho_p.resize(p.np());
    if (ring_kinetic && psi_p.size() < p.np()) psi_p.resize(p.np());
    for (std::size_t i = 0; i < p.np(); ++i) {
      const double* x = &p.pos[3 * i];
      const double rho = radial(x[0], x[1]);
      rho_p[i] = rho;
      if (ring_kinetic) psi_p[i] = std::atan2(x[1], x[0]);
      if (rho <= r_lo || rho >= r_hi) continue;
      int f = 0, l = 0;
      az.indices_within(x[2] - h, x[2] + h, f, l);
      slabs.put(slabs.particles, i, f, l);
    }
    if (contacts)
      for (std::size_t c = 0; c < p.nc(); ++c) {
        if (c_rmin[c] >= r_hi || c_rmax[c] <= r_lo) continue;
        const double* a = &p.ca[3 * c];
        const double* b = &p.cb[3 * c];
        int f = 0, l = 0;
        az.indices_within(std::min(a[2], b[2]) - h, std::max(a[2], b[2]) + h, f, l);
        if (f > l) continue;
        const double mid = dz_row > 0.0 ? (0.5 * (a[2] + b[2]) - az.lo) / dz_row : 0.0;
        const int k_mid = static_cast<int>(std::clamp(std::round(mid), 0.0, static_cast<double>(az.n - 1)));
        slabs.put(slabs.contacts, c, k_mid, k_mid);
      }
    // Rows [first, last] of each slab's contact-stress buffer.
    const auto n_slabs = static_cast<std::size_t>(slabs.count);
    std::vector<int> buf_first(n_slabs), buf_last(n_slabs);
    for (std::size_t sl = 0; sl < n_slabs; ++sl) {
      buf_first[sl] = std::max(0, slabs.begin[sl] - margin);
      buf_last[sl] = std::min(az.n - 1, slabs.begin[sl + 1] - 1 + margin);
    }
    if (scratch.slab_stress.size() < n_slabs) scratch.slab_stress.resize(n_slabs);
    const auto nraw = static_cast<std::size_t>(lay_.nraw);
    const auto nr = static_cast<std::size_t>(ar.n);
    const auto& rule = gauss_legendre(s_.segment_order);
    std::vector<double> r_at(nr), z_at(static_cast<std::size_t>(az.n));
    for (int k = 0; k < ar.n; ++k) r_at[static_cast<std::size_t>(k)] = ar.at(k);
    for (int k = 0; k < az.n; ++k) z_at[static_cast<std::size_t>(k)] = az.at(k);
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
    for (int sl = 0; sl < slabs.count; ++sl) {
      const int k_begin = slabs.begin[static_cast<std::size_t>(sl)], k_end = slabs.begin[static_cast<std::size_t>(sl) + 1] - 1;
      Batch pb;  // one particle's rings
      std::vector<std::size_t> ring_at;  // their grid points
      for (std::uint32_t i : slabs.particles[static_cast<std::size_t>(sl)]) {
        const double* x = &p.pos[3 * i];
        const double* v = &p.vel[3 * i];
        const double rho = rho_p[i];
        const double c = rho > 0.0 ? x[0] / rho : 1.0, sn = rho > 0.0 ? x[1] / rho : 0.0;
        const double vc[3] = {v[0] * c + v[1] * sn, -v[0] * sn + v[1] * c, v[2]};
        const double m = p.mass[i], vol = p.volume[i];
        double mvv[9];
        for (int a = 0; a < 3; ++a)
          for (int b = 0; b < 3; ++b) mvv[a * 3 + b] = m * vc[a] * vc[b];
        int r0, r1, z0, z1;
        ar.indices_within(rho - h, rho + h, r0, r1);
        az.indices_within(x[2] - h, x[2] + h, z0, z1);
        z0 = std::max(z0, k_begin);
        z1 = std::min(z1, k_end);
        if (z1 < z0) continue;
        // The rings within reach of the particle, as one batch of ring moments.
        std::size_t n = 0;
        for (int kr = r0; kr <= r1; ++kr) {
          const double r = r_at[static_cast<std::size_t>(kr)], dr2 = (r - rho) * (r - rho);
          if (dr2 >= h2) continue;
          pb.size_points(n + static_cast<std::size_t>(z1 - z0 + 1));
          if (ring_at.size() < pb.dm2.size()) ring_at.resize(pb.dm2.size());
          for (int kz = z0; kz <= z1; ++kz) {
            const double dz = z_at[static_cast<std::size_t>(kz)] - x[2];
            if (dr2 + dz * dz >= h2) continue;
            pb.dm2[n] = dr2 + dz * dz;
            pb.rr[n] = r * rho;
            ring_at[n] = static_cast<std::size_t>(kr) + nr * static_cast<std::size_t>(kz);
            ++n;
          }
        }
        k_.ring_batch(n, pb.dm2.data(), pb.rr.data(), nullptr, pb.m0.data(), pb.m1.data(), pb.m2.data());
        for (std::size_t k = 0; k < n; ++k) {
          const RingMoments j{pb.m0[k], pb.m1[k], pb.m2[k]};
          double* out = &raw[ring_at[k] * nraw];
          out[lay_.rho] += m * j.m0;
          out[lay_.vol] += vol * j.m0;
          out[lay_.mom + 0] += m * vc[0] * j.m1;
          out[lay_.mom + 1] += m * vc[1] * j.m1;
          out[lay_.mom + 2] += m * vc[2] * j.m0;
          ring_tensor(mvv, j, 1.0, out + lay_.mvv);
        }
      }
      if (ring_kinetic)
        ring_kinetic_rows(k_, ar, az, scratch.angles, {p.pos.data(), p.vel.data(), p.mass.data(), rho_p.data(), psi_p.data()},
                          slabs.particles[static_cast<std::size_t>(sl)], k_begin, k_end, &raw[static_cast<std::size_t>(lay_.kin)],
                          nraw);
      if (!contacts) continue;
      // This slab's contact stress, rows buf_first .. buf_last (every row its contacts reach).
      const int b_first = buf_first[static_cast<std::size_t>(sl)];
      std::vector<double>& stress = scratch.slab_stress[static_cast<std::size_t>(sl)];
      stress.assign(static_cast<std::size_t>(buf_last[static_cast<std::size_t>(sl)] - b_first + 1) * nr * 9, 0.0);
      auto stress_at = [&](int kr, int kz) {
        return &stress[(static_cast<std::size_t>(kz - b_first) * nr + static_cast<std::size_t>(kr)) * 9];
      };

      if (s_.contact_integral == ContactIntegral::nodes) {
        // Approximate: each contact becomes segment_order point sources along its branch.
        std::vector<double> dz2v(static_cast<std::size_t>(az.n)), zfv(static_cast<std::size_t>(az.n));
        for (std::uint32_t ci : slabs.contacts[static_cast<std::size_t>(sl)]) {
          const double* a = &p.ca[3 * ci];
          const double* b = &p.cb[3 * ci];
          const double d[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
          for (std::size_t q = 0; q < rule.x.size(); ++q) {
            const Node nd = node_at(a, d, &p.ct[9 * ci], rule.x[q], rule.w[q]);
            int r0, r1, z0, z1;
            ar.indices_within(nd.rho - h, nd.rho + h, r0, r1);
            az.indices_within(nd.z - h, nd.z + h, z0, z1);
            if (z1 < z0) continue;
            for (int kz = z0; kz <= z1; ++kz) {
              const double dz = az.at(kz) - nd.z;
              dz2v[static_cast<std::size_t>(kz - z0)] = dz * dz;
              zfv[static_cast<std::size_t>(kz - z0)] = k_.z_factor(dz * dz);
            }
            for (int kr = r0; kr <= r1; ++kr) {
              const double r = ar.at(kr), dr = r - nd.rho;
              if (dr * dr >= h2) continue;
              const auto col = k_.column(r * nd.rho, dr * dr);
              for (int kz = z0; kz <= z1; ++kz) {
                const double dz2 = dz2v[static_cast<std::size_t>(kz - z0)];
                if (dr * dr + dz2 >= h2) continue;
                ring_tensor(nd.t, k_.ring(col, dz2, zfv[static_cast<std::size_t>(kz - z0)]), -nd.weight, stress_at(kr, kz));
              }
            }
          }
        }
        continue;
      }
      // Quadrature orders, n = segment_order (measured against n = 16: docs/cg.md, "Accuracy"). The
      // integrand is hardest near the axis, where a branch's azimuth turns fast: there every rule
      // has order n. For a kernel whose Gauss rules converge geometrically (Kernel::analytic), a
      // contact whose branch stays at least h from the axis gets n - 2 on its fixed nodes and
      // n - 1 on pieces, and anywhere a piece whose kernel factor stays below 1/5 of its peak
      // (meridional distance >= w sqrt(2 ln 5) from the ring) gets n - 2: its error scales with
      // its size.
      const int n_order = s_.segment_order, cut = Kernel::analytic ? 1 : 0;
      const auto& rule_lower = gauss_legendre(std::max(2, n_order - cut));
      const auto& rule_lowest = gauss_legendre(std::max(2, n_order - 2 * cut));
      const double faint_dm2 = Kernel::analytic ? 2.0 * std::log(5.0) * k_.width() * k_.width() : 2.0 * h2;
      BranchNodes fixed, pieces;  // the fixed composite rule; the pieces' nodes of one contact
      std::vector<double> fixed_s, fixed_w;
      std::vector<double> node_dz2, node_gauss_z;  // per grid row and fixed node
      Batch batch;
      for (std::uint32_t ci : slabs.contacts[static_cast<std::size_t>(sl)]) {
        const double* a = &p.ca[3 * ci];
        const double* b = &p.cb[3 * ci];
        const double d[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
        int r0, r1, z0, z1;
        ar.indices_within(c_rmin[ci] - h, c_rmax[ci] + h, r0, r1);
        az.indices_within(std::min(a[2], b[2]) - h, std::max(a[2], b[2]) + h, z0, z1);
        if (z1 < z0 || r1 < r0) continue;
        const double len = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
        // rho^2 along the segment: rho2_0 + rho2_1 s + rho2_2 s^2
        const double rho2_0 = a[0] * a[0] + a[1] * a[1], rho2_1 = 2.0 * (a[0] * d[0] + a[1] * d[1]),
                     rho2_2 = d[0] * d[0] + d[1] * d[1];
        const bool far = c_rmin[ci] >= h;
        const auto& fixed_rule = far ? rule_lowest : rule;
        const auto& piece_rule = far ? rule_lower : rule;
        // Samples along the segment, a quarter of h apart: what happens between two of them is
        // bounded (see the rings' loop), and only where a bound cannot decide are the reach
        // crossings searched for exactly.
        const int ns = std::min(std::max(2, static_cast<int>(std::ceil(4.0 * len / h))), 32);
        const double sample_gap = len / ns, gap2_4 = 0.25 * sample_gap * sample_gap;
        double srho[34], sz[34];
        for (int q = 0; q <= ns; ++q) {
          const double s = static_cast<double>(q) / ns;
          srho[q] = radial(a[0] + s * d[0], a[1] + s * d[1]);
          sz[q] = a[2] + s * d[2];
        }
        // rho(s) is convex, rho'' = L_xy^2 rho_c^2 / rho^3 (rho_c: the line's distance from the
        // axis), largest where rho is smallest: its bound on each sample interval.
        double rho_pp[33];
        {
          const double rc2 = rho2_2 > 0.0 ? std::max(0.0, rho2_0 - 0.25 * rho2_1 * rho2_1 / rho2_2) : 0.0;
          const double sc = rho2_2 > 0.0 ? -0.5 * rho2_1 / rho2_2 : -1.0;
          for (int q = 0; q < ns; ++q) {
            const double s0 = static_cast<double>(q) / ns, s1 = static_cast<double>(q + 1) / ns;
            const double rmin = std::min(srho[q], srho[q + 1]);
            if (rho2_2 == 0.0) rho_pp[q] = 0.0;
            else if (sc >= s0 && sc <= s1) rho_pp[q] = rc2 > 0.0 ? rho2_2 / std::sqrt(rc2) : std::numeric_limits<double>::infinity();
            else rho_pp[q] = rho2_2 * rc2 / (rmin * rmin * rmin);
          }
        }
        // The fixed Gauss nodes (composite over the branch's cuts) serve every ring that has the
        // whole branch within reach; their Gaussian factor splits into a row's and a column's part.
        double cuts[kMaxCuts];
        const int ncut = branch_cuts(a, d, len, k_.width(), cuts);
        const int order = static_cast<int>(fixed_rule.x.size());
        const int ng = (ncut + 1) * order;
        fixed_s.resize(static_cast<std::size_t>(ng));
        fixed_w.resize(static_cast<std::size_t>(ng));
        for (int pnl = 0; pnl <= ncut; ++pnl) {
          const double p0 = pnl == 0 ? 0.0 : cuts[pnl - 1], p1 = pnl == ncut ? 1.0 : cuts[pnl];
          for (int k = 0; k < order; ++k) {
            fixed_s[static_cast<std::size_t>(pnl * order + k)] = p0 + (p1 - p0) * fixed_rule.x[static_cast<std::size_t>(k)];
            fixed_w[static_cast<std::size_t>(pnl * order + k)] = (p1 - p0) * fixed_rule.w[static_cast<std::size_t>(k)];
          }
        }
        fixed.set(a, d, ng, fixed_s.data(), fixed_w.data());
        const auto nrow = static_cast<std::size_t>(z1 - z0 + 1);
        node_dz2.resize(static_cast<std::size_t>(ng) * nrow);
        node_gauss_z.resize(static_cast<std::size_t>(ng) * nrow);
        for (std::size_t k = 0; k < nrow; ++k) {
          const double zk = z_at[static_cast<std::size_t>(z0) + k];
          for (int g = 0; g < ng; ++g) {
            const double dz = zk - fixed.z[g];
            node_dz2[k * static_cast<std::size_t>(ng) + static_cast<std::size_t>(g)] = dz * dz;
          }
        }
        k_.gauss_factors(node_dz2.size(), node_dz2.data(), node_gauss_z.data(), 1.0);
        const double* t = &p.ct[9 * ci];
        // Every piece of a row has at most this many nodes.
        const std::size_t row_nodes = static_cast<std::size_t>(kMaxRoots + ncut + 1) * rule.x.size();
        batch.clear();
        std::size_t n_piece_nodes = 0;
        for (int kr = r0; kr <= r1; ++kr) {
          const double r = r_at[static_cast<std::size_t>(kr)];
          // The rows within reach of the branch: every point of it lies within half a sample gap
          // of a sample (in the meridional plane too), so a ring at height zf within reach of
          // some point has a sample q with |zf - z_q| < sqrt(hs^2 - (rho_q - r)^2), hs = h + gap/2.
          double sdr2[34];
          const double hs2 = (h + 0.5 * sample_gap) * (h + 0.5 * sample_gap);
          double z_lo = std::numeric_limits<double>::infinity(), z_hi = -z_lo;
          for (int q = 0; q <= ns; ++q) {
            sdr2[q] = (srho[q] - r) * (srho[q] - r);
            if (sdr2[q] < hs2) {
              const double half = std::sqrt(hs2 - sdr2[q]);
              z_lo = std::min(z_lo, sz[q] - half);
              z_hi = std::max(z_hi, sz[q] + half);
            }
          }
          if (!(z_lo < z_hi)) continue;
          int row_lo = z0, row_hi = z1;
          if (dz_row > 0.0) {
            row_lo = std::max(z0, static_cast<int>(std::floor((z_lo - az.lo) / dz_row)));
            row_hi = std::min(z1, static_cast<int>(std::ceil((z_hi - az.lo) / dz_row)));
          }
          // f (below) can only be negative where a branch point is closer to the axis than h - r.
          const bool whole_rings = r + c_rmin[ci] < h;
          const int column = batch.n_columns++;
          batch.size_columns(static_cast<std::size_t>(batch.n_columns) * static_cast<std::size_t>(ng));
          double* col_dr2 = &batch.col_dr2[static_cast<std::size_t>(column * ng)];
          double* col_rr = &batch.col_rr[static_cast<std::size_t>(column * ng)];
          for (int g = 0; g < ng; ++g) {
            const double dr = fixed.rho[g] - r;
            col_dr2[g] = dr * dr;
            col_rr[g] = r * fixed.rho[static_cast<std::size_t>(g)];
          }
          const double r2_h2 = r * r - h2, r2x4 = 4.0 * r * r;
          // g'' = 2 len^2 - 2 r rho'' >= -K: between two samples g exceeds the larger of them by
          // at most K (ds)^2 / 8 (the bump below), so two samples within reach by more than that
          // have every point between them within reach.
          double bump[33];
          const double ds2 = 1.0 / (static_cast<double>(ns) * ns);
          for (int q = 0; q < ns; ++q) bump[q] = r > 0.0 ? std::max(0.0, r * rho_pp[q] - len * len) * 0.25 * ds2 : 0.0;
          // Sort the column's rings: whole branch within reach (the fixed nodes) or not (pieces
          // between the crossings of the reach, each with its own nodes).
          for (int kz = row_lo; kz <= row_hi; ++kz) {
            const double zf = z_at[static_cast<std::size_t>(kz)];
            // g < 0: the source point is within reach of the ring (some arc is inside the cut);
            // f < 0: the whole ring is within reach. Where either changes sign along the segment
            // the integrand has a square-root edge; the pieces between such points are smooth.
            double g[34], f[34];
            int n_in = 0;
            double dmin2 = h2 + gap2_4;
            for (int q = 0; q <= ns; ++q) {
              const double dz2 = (sz[q] - zf) * (sz[q] - zf);
              g[q] = sdr2[q] + dz2 - h2;
              n_in += g[q] < 0.0;
              dmin2 = std::min(dmin2, g[q] + h2);
            }
            // g'' <= 2 len^2, so between two samples g is at least the smaller of them minus
            // gap^2 / 4: samples all that far out of reach mean the whole branch is.
            if (n_in == 0 && dmin2 >= h2 + gap2_4) continue;
            if (whole_rings)
              for (int q = 0; q <= ns; ++q) f[q] = (srho[q] + r) * (srho[q] + r) + (sz[q] - zf) * (sz[q] - zf) - h2;
            else
              std::fill(f, f + ns + 1, 1.0);
            // Cut [0, 1] at every crossing of the reach (a root of g or f); integrate the pieces
            // within reach. A sample interval that the bounds above leave undecided is searched
            // for every root of g f (a quartic in s; at r = 0, where g = f, the quadratic g).
            double bp[kMaxRoots + kMaxCuts + 2];
            bool bx[kMaxRoots + kMaxCuts + 2];  // bp is a crossing of the reach
            int nb = 0;
            bx[nb] = false, bp[nb++] = 0.0;
            for (int c = 0; c < ncut; ++c) bx[nb] = false, bp[nb++] = cuts[c];
            const int nb_fixed = nb;
            const double ez = a[2] - zf;
            const ReachPoly poly = ReachPoly::of(rho2_0 + ez * ez + r2_h2, rho2_1 + 2.0 * ez * d[2], rho2_2 + d[2] * d[2],
                                                 r2x4 * rho2_0, r2x4 * rho2_1, r2x4 * rho2_2);
            for (int q = 0; q < ns; ++q) {
              const double g0 = g[q], g1 = g[q + 1];
              if (g0 >= 0.0 && g1 >= 0.0 && std::min(g0, g1) >= gap2_4) continue;  // out of reach throughout
              if (g0 < 0.0 && g1 < 0.0 && std::max(g0, g1) + bump[q] < 0.0 && (!whole_rings || (f[q] < 0.0 && f[q + 1] < 0.0)))
                continue;  // within reach throughout (f < 0 at both ends: f is convex), no edge
              const double s0 = static_cast<double>(q) / ns, s1 = static_cast<double>(q + 1) / ns;
              const double p0 = poly.at(s0), p1 = poly.at(s1);
              if (bump[q] == 0.0 && !whole_rings && (g0 < 0.0) != (g1 < 0.0)) {
                // g convex here and f > 0: one crossing, of g.
                if (nb < nb_fixed + kMaxRoots) bx[nb] = true, bp[nb++] = bracketed_newton(poly, s0, s1, p0, p1, p1 >= 0.0);
                continue;
              }
              reach_roots(poly, s0, s1, p0, p1, kRootDepth, bp, bx, nb, nb_fixed + kMaxRoots);
            }
            if (nb == nb_fixed) {
              if (n_in == ns + 1) {  // no edge: the whole branch is within reach
                batch.inside.push_back({kr, kz, column});
                continue;
              }
              if (n_in == 0) continue;  // a dip towards the reach that stays outside it
              // (else a sample on an edge, to round-off: the pieces below sort it out)
            }
            bx[nb] = false, bp[nb++] = 1.0;
            // Roots come in order; the branch's cuts are merged in by insertion sort.
            if (ncut > 0)
              for (int i = 1; i < nb; ++i)
                for (int j = i; j > 0 && bp[j] < bp[j - 1]; --j) {
                  std::swap(bp[j], bp[j - 1]);
                  std::swap(bx[j], bx[j - 1]);
                }
            // The samples bound the meridional distance from below to within half their spacing.
            const double dm_lo = std::max(0.0, std::sqrt(dmin2) - 0.5 * sample_gap);
            const auto& erule = dm_lo * dm_lo >= faint_dm2 ? rule_lowest : piece_rule;
            const int eorder = static_cast<int>(erule.x.size());
            batch.edges.push_back({kr, kz, static_cast<int>(n_piece_nodes)});
            batch.size_pieces(n_piece_nodes + row_nodes);
            for (int q = 0; q + 1 < nb; ++q) {
              const double s0 = bp[q], s1 = bp[q + 1];
              if (!(s1 > s0)) continue;
              const double sm = 0.5 * (s0 + s1);
              if (whole_rings) {
                const double rm = radial(a[0] + sm * d[0], a[1] + sm * d[1]) - r, zm = a[2] + sm * d[2] - zf;
                if (rm * rm + zm * zm >= h2) continue;
              } else if (poly.at(sm) >= 0.0) {
                continue;  // f > 0 here, so g < 0 where g f is (at r = 0 the polynomial is g)
              }
              // Gauss-Legendre over the piece; where an end is a crossing of the reach the
              // integrand has a square-root edge, which a map with a vanishing derivative at that
              // end makes smooth: s - s0 = span u^2 (edge at s0), s1 - s = span (1 - u)^2 (at s1),
              // s - s0 = span (3u^2 - 2u^3) (both).
              const double span = s1 - s0;
              const bool x0 = bx[q], x1 = bx[q + 1];
              double* ps = &batch.s[n_piece_nodes];
              double* pw = &batch.w[n_piece_nodes];
              double* pz = &batch.zf[n_piece_nodes];
              double* pr = &batch.rf[n_piece_nodes];
              for (int k = 0; k < eorder; ++k) {
                const double u = erule.x[static_cast<std::size_t>(k)], wk = erule.w[static_cast<std::size_t>(k)] * span;
                double sk = s0 + span * u, jk = wk;
                if (x0 && x1) sk = s0 + span * u * u * (3.0 - 2.0 * u), jk = wk * 6.0 * u * (1.0 - u);
                else if (x0) sk = s0 + span * u * u, jk = wk * 2.0 * u;
                else if (x1) sk = s1 - span * (1.0 - u) * (1.0 - u), jk = wk * 2.0 * (1.0 - u);
                ps[k] = sk;
                pw[k] = jk;
                pz[k] = zf;
                pr[k] = r;
              }
              n_piece_nodes += static_cast<std::size_t>(eorder);
            }
          }
        }
        // The contact's rings in two batches of ring moments, each over all its columns: whole
        // branch within reach (the fixed nodes), and reached by part of it (the pieces' nodes).
        const auto ngs = static_cast<std::size_t>(ng);
        if (!batch.inside.empty()) {
          const std::size_t n_col_nodes = static_cast<std::size_t>(batch.n_columns) * ngs;
          k_.gauss_factors(n_col_nodes, batch.col_dr2.data(), batch.col_gauss.data(), k_.norm());
          const std::size_t n = batch.inside.size() * ngs;
          batch.size_points(n);
          for (std::size_t j = 0; j < batch.inside.size(); ++j) {
            const std::size_t row = static_cast<std::size_t>(batch.inside[j].kz - z0) * ngs;
            const std::size_t col = static_cast<std::size_t>(batch.inside[j].index) * ngs;
            double* dm2 = &batch.dm2[j * ngs];
            double* rr = &batch.rr[j * ngs];
            double* gs = &batch.gauss[j * ngs];
            for (std::size_t gi = 0; gi < ngs; ++gi) {
              dm2[gi] = batch.col_dr2[col + gi] + node_dz2[row + gi];
              rr[gi] = batch.col_rr[col + gi];
              gs[gi] = batch.col_gauss[col + gi] * node_gauss_z[row + gi];
            }
          }
          k_.ring_batch(n, batch.dm2.data(), batch.rr.data(), batch.gauss.data(), batch.m0.data(), batch.m1.data(),
                        batch.m2.data());
          for (std::size_t j = 0; j < batch.inside.size(); ++j) {
            const std::size_t o = j * ngs;
            subtract_ring_tensor(t, fixed.sums(0, ngs, &batch.m0[o], &batch.m1[o], &batch.m2[o]),
                                 stress_at(batch.inside[j].kr, batch.inside[j].kz));
          }
        }
        if (!batch.edges.empty()) {
          const std::size_t n = n_piece_nodes;
          batch.size_points(n);
          pieces.set(a, d, static_cast<int>(n), batch.s.data(), batch.w.data());
          for (std::size_t i = 0; i < n; ++i) {
            const double dr = pieces.rho[i] - batch.rf[i], dz = pieces.z[i] - batch.zf[i];
            batch.dm2[i] = dr * dr + dz * dz;
            batch.rr[i] = batch.rf[i] * pieces.rho[i];
          }
          k_.ring_batch(n, batch.dm2.data(), batch.rr.data(), nullptr, batch.m0.data(), batch.m1.data(), batch.m2.data());
          for (std::size_t j = 0; j < batch.edges.size(); ++j) {
            const auto first = static_cast<std::size_t>(batch.edges[j].index);
            const std::size_t last = j + 1 < batch.edges.size() ? static_cast<std::size_t>(batch.edges[j + 1].index) : n;
            subtract_ring_tensor(t, pieces.sums(first, last - first, &batch.m0[first], &batch.m1[first], &batch.m2[first]),
                                 stress_at(batch.edges[j].kr, batch.edges[j].kz));
          }
        }
      }
    }
    if (!contacts) return;
    for (std::size_t sl = 0; sl < n_slabs; ++sl) {
      const std::vector<double>& stress = scratch.slab_stress[sl];
      for (int kz = buf_first[sl]; kz <= buf_last[sl]; ++kz)
        for (std::size_t kr = 0; kr < nr; ++kr) {
          const double* from = &stress[(static_cast<std::size_t>(kz - buf_first[sl]) * nr + kr) * 9];
          double* to = &raw[(kr + nr * static_cast<std::size_t>(kz)) * nraw + static_cast<std::size_t>(lay_.sc)];
          for (int c = 0; c < 9; ++c) to[c] += from[c];
        }
    }
  }

  // Per-thread scratch of one contact's rings (exact contact integral): the rings of each kind,
  // the fixed nodes' column factors, the pieces' nodes, and the points of one ring_batch call
  // (also used alone, for a particle's rings). One call per kind and contact, not per column:
  // the vectorised loops then run over hundreds of points instead of a handful.
  struct Batch {
    struct Ring {
      int kr, kz;
      int index;  // inside: the ring's column (col_*); edge: its first piece node
    };
    std::vector<Ring> inside, edges;
    int n_columns = 0;
    std::vector<double> col_dr2, col_rr, col_gauss;  // per column and fixed node
    std::vector<double> s, w, zf, rf;                // piece nodes: parameter, weight, ring height, radius
    std::vector<double> dm2, rr, gauss, m0, m1, m2;
    void clear() {
      inside.clear();
      edges.clear();
      n_columns = 0;
    }
    void size_columns(std::size_t n) {
      if (col_dr2.size() >= n) return;
      for (auto* v : {&col_dr2, &col_rr, &col_gauss}) v->resize(2 * n);
    }
    void size_pieces(std::size_t n) {
      if (s.size() >= n) return;
      for (auto* v : {&s, &w, &zf, &rf}) v->resize(2 * n);
    }
    void size_points(std::size_t n) {
      if (dm2.size() >= n) return;
      for (auto* v : {&dm2, &rr, &gauss, &m0, &m1, &m2}) v->resize(2 * n);
    }
  };

  // The reach crossings of a ring (r, zf) along a segment are the roots in s of
  //   g = (rho - r)^2 + dz^2 - h^2   (the ring's nearest point at distance h) and
  //   f = (rho + r)^2 + dz^2 - h^2   (its farthest point),
  // rho and dz the segment point's distance from the axis and height above the ring. With rho^2
  // and dz^2 quadratic in s, g f = A^2 - 4 r^2 rho^2, A = rho^2 + r^2 + dz^2 - h^2, is a quartic:
  // its real roots are all the crossings (at most four), and finding them needs no square root.
  // At r = 0, g = f = A: the polynomial is then A itself (g f = A^2 has only double roots).
  struct ReachPoly {
    double c[5];  // P(s) = c0 + c1 s + ... + c4 s^4
    // A = a0 + a1 s + a2 s^2,  4 r^2 rho^2 = b0 + b1 s + b2 s^2
    static ReachPoly of(double a0, double a1, double a2, double b0, double b1, double b2) {
      if (b0 == 0.0 && b1 == 0.0 && b2 == 0.0) return {{a0, a1, a2, 0.0, 0.0}};
      return {{a0 * a0 - b0, 2.0 * a0 * a1 - b1, a1 * a1 + 2.0 * a0 * a2 - b2, 2.0 * a1 * a2, a2 * a2}};
    }
    double at(double s) const { return c[0] + s * (c[1] + s * (c[2] + s * (c[3] + s * c[4]))); }
    void operator()(double s, double& value, double& slope) const {
      value = at(s);
      slope = c[1] + s * (2.0 * c[2] + s * (3.0 * c[3] + s * 4.0 * c[4]));
    }
  };
  static constexpr int kMaxRoots = 8;    // a quartic has 4; room for a root found twice at a sample
  static constexpr int kRootDepth = 40;  // bisections: intervals down to 2^-40 of a sample gap
  // Every root of P in (s0, s1) (p0, p1: P there), appended to bp in order. With P's Taylor
  // coefficients c_k at the midpoint and half-width e, |P - c0| <= sum |c_k| e^k excludes a root,
  // and |P' - c1| < |c1| makes P monotone (one root where the ends differ in sign, by Newton);
  // otherwise the interval is halved. A double root (tangency, no sign change) ends at the depth.
  static void reach_roots(const ReachPoly& P, double s0, double s1, double p0, double p1, int depth, double* bp, bool* bx,
                          int& nb, int nb_max) {
    const double m = 0.5 * (s0 + s1), e = 0.5 * (s1 - s0);
    const double* c = P.c;
    const double t1 = c[1] + m * (2.0 * c[2] + m * (3.0 * c[3] + m * 4.0 * c[4]));
    const double t2 = c[2] + m * (3.0 * c[3] + m * 6.0 * c[4]);
    const double t3 = c[3] + m * 4.0 * c[4];
    const double a1 = std::abs(t1) * e, a2 = std::abs(t2) * e * e, a3 = std::abs(t3) * e * e * e,
                 a4 = std::abs(c[4]) * e * e * e * e;
    const double pm = P.at(m);
    if (std::abs(pm) > a1 + a2 + a3 + a4) return;
    const bool change = (p0 < 0.0) != (p1 < 0.0);
    if (a1 > 2.0 * a2 + 3.0 * a3 + 4.0 * a4 || depth == 0) {
      if (change && nb < nb_max) bx[nb] = true, bp[nb++] = bracketed_newton(P, s0, s1, p0, p1, p1 >= 0.0);
      return;
    }
    reach_roots(P, s0, m, p0, pm, depth - 1, bp, bx, nb, nb_max);
    reach_roots(P, m, s1, pm, p1, depth - 1, bp, bx, nb, nb_max);
  }
  // The root in (s0, s1) of a function that changes sign there (v0, v1: the crossing function's
  // samples at the ends, for the secant start; positive_at_s1: the sign of F at s1). Newton, kept
  // inside the bracket (bisection when a step would leave it), until a step is below 1e-3 (the
  // next one is then good to ~1e-6). The integrand has a square-root edge there, so an error e in
  // s costs ~e^1.5 of the piece's integral (a stop at 1e-2, good to ~1e-4, cost 1e-5 of the
  // maximum on single contacts: tests/cg/test_axis_contact.cpp).
  template <class F>
  static double bracketed_newton(const F& fn, double s0, double s1, double v0, double v1, bool positive_at_s1) {
    double s = (s0 * v1 - s1 * v0) / (v1 - v0);
    for (int it = 0; it < 60; ++it) {
      double value = 0.0, slope = 0.0;
      fn(s, value, slope);
      if (value == 0.0) return s;
      if ((value > 0.0) == positive_at_s1) s1 = s;
      else s0 = s;
      double next = slope != 0.0 ? s - value / slope : 0.5 * (s0 + s1);
      if (!(next > s0 && next < s1)) next = 0.5 * (s0 + s1);
      if (std::abs(next - s) < 1e-3 || s1 - s0 < 1e-12) return next;  // next is then good to ~1e-6
      s = next;
    }
    return s;
  }

  // ---- points: gather per field point through a cell list -----------------------------------

  struct Cells {
    double lo[3] = {0, 0, 0}, size = 1.0;
    int n[3] = {1, 1, 1};
    std::vector<std::uint32_t> start, items;
    void build(const std::vector<double>& centres, std::size_t count, double cell, int dims) {
      double hi[3] = {0, 0, 0};
      for (int a = 0; a < 3; ++a) {
        lo[a] = std::numeric_limits<double>::infinity();
        hi[a] = -std::numeric_limits<double>::infinity();
      }
      for (std::size_t i = 0; i < count; ++i)
        for (int a = 0; a < dims; ++a) {
          lo[a] = std::min(lo[a], centres[3 * i + static_cast<std::size_t>(a)]);
          hi[a] = std::max(hi[a], centres[3 * i + static_cast<std::size_t>(a)]);
        }
      if (count == 0)
        for (int a = 0; a < 3; ++a) lo[a] = hi[a] = 0.0;
      size = cell;
      double total = 1.0;
      for (int a = 0; a < 3; ++a) {
        n[a] = a < dims ? std::max(1, static_cast<int>(std::floor((hi[a] - lo[a]) / size)) + 1) : 1;
        total *= n[a];
      }
      while (total > 4e6) {  // keep the table small for sparse, spread-out data
        size *= 2.0;
        total = 1.0;
        for (int a = 0; a < 3; ++a) {
          n[a] = a < dims ? std::max(1, static_cast<int>(std::floor((hi[a] - lo[a]) / size)) + 1) : 1;
          total *= n[a];
        }
      }
      const auto ncell = static_cast<std::size_t>(total);
      start.assign(ncell + 1, 0);
      std::vector<std::uint32_t> cell_of(count);
      for (std::size_t i = 0; i < count; ++i) {
        std::size_t idx = 0, mul = 1;
        for (int a = 0; a < dims; ++a) {
          const int k = std::clamp(static_cast<int>((centres[3 * i + static_cast<std::size_t>(a)] - lo[a]) / size), 0, n[a] - 1);
          idx += static_cast<std::size_t>(k) * mul;
          mul *= static_cast<std::size_t>(n[a]);
        }
        cell_of[i] = static_cast<std::uint32_t>(idx);
        ++start[idx + 1];
      }
      for (std::size_t c = 0; c < ncell; ++c) start[c + 1] += start[c];
      items.resize(count);
      std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
      for (std::size_t i = 0; i < count; ++i) items[fill[cell_of[i]]++] = static_cast<std::uint32_t>(i);
    }
    template <class F>
    void visit(const double* x, double reach, int dims, F&& f) const {
      int k0[3] = {0, 0, 0}, k1[3] = {0, 0, 0};
      for (int a = 0; a < dims; ++a) {
        k0[a] = std::max(0, static_cast<int>(std::floor((x[a] - reach - lo[a]) / size)));
        k1[a] = std::min(n[a] - 1, static_cast<int>(std::floor((x[a] + reach - lo[a]) / size)));
        if (k0[a] > k1[a]) return;
      }
      for (int k = k0[2]; k <= k1[2]; ++k)
        for (int j = k0[1]; j <= k1[1]; ++j)
          for (int i = k0[0]; i <= k1[0]; ++i) {
            const std::size_t c = static_cast<std::size_t>(i) +
                                  static_cast<std::size_t>(n[0]) * (static_cast<std::size_t>(j) + static_cast<std::size_t>(n[1]) * static_cast<std::size_t>(k));
            for (std::uint32_t e = start[c]; e < start[c + 1]; ++e) f(items[e]);
          }
    }
  };

  void points(const Prepared& p, std::vector<double>& raw, int threads) const {
    const int D = s_.grid.points_dim;
    const double h = k_.radius(), h2 = k_.radius2();
    std::vector<double> grid_pts(3 * s_.grid.points.size());
    for (std::size_t k = 0; k < s_.grid.points.size(); ++k) {
      const Vec3& q = s_.grid.points[k];
      if (D == 2) {
        grid_pts[3 * k] = q.x;
        grid_pts[3 * k + 1] = s_.grid.plane == Plane::xz ? q.z : q.y;
        grid_pts[3 * k + 2] = 0.0;
      } else {
        grid_pts[3 * k] = q.x;
        grid_pts[3 * k + 1] = q.y;
        grid_pts[3 * k + 2] = q.z;
      }
    }
    Cells pc;
    pc.build(p.pos, p.np(), h, D);
    const bool contacts = s_.fields.contact_stress;
    Cells cc;
    std::vector<double> mid;
    double half_max = 0.0;
    if (contacts) {
      mid.resize(3 * p.nc());
      for (std::size_t c = 0; c < p.nc(); ++c) {
        double l2 = 0.0;
        for (int a = 0; a < 3; ++a) {
          const auto ia = 3 * c + static_cast<std::size_t>(a);
          mid[ia] = 0.5 * (p.ca[ia] + p.cb[ia]);
          l2 += (p.cb[ia] - p.ca[ia]) * (p.cb[ia] - p.ca[ia]);
        }
        half_max = std::max(half_max, 0.5 * std::sqrt(l2));
      }
      cc.build(mid, p.nc(), h + half_max, D);
    }
    const auto nraw = static_cast<std::size_t>(lay_.nraw);
    const int vd = lay_.vd;
    const auto npts = static_cast<std::int64_t>(s_.grid.points.size());
#pragma omp parallel for schedule(dynamic, 64) num_threads(threads)
    for (std::int64_t k = 0; k < npts; ++k) {
      const double* x = &grid_pts[3 * static_cast<std::size_t>(k)];
      double* out = &raw[static_cast<std::size_t>(k) * nraw];
      pc.visit(x, h, D, [&](std::uint32_t i) {
        double r2 = 0.0;
        for (int a = 0; a < D; ++a) r2 += (x[a] - p.pos[3 * i + static_cast<std::size_t>(a)]) * (x[a] - p.pos[3 * i + static_cast<std::size_t>(a)]);
        if (r2 < h2) stamp_particle_cartesian(p, i, k_.value(r2), out, vd);
      });
      if (!contacts) continue;
      cc.visit(x, h + half_max, D, [&](std::uint32_t c) {
        const double* a = &p.ca[3 * c];
        const double* b = &p.cb[3 * c];
        const double* t = &p.ct[9 * c];
        double qd = 0.0, q2 = 0.0, l2 = 0.0;
        for (int u = 0; u < D; ++u) {
          const double q = x[u] - a[u], d = b[u] - a[u];
          qd += q * d;
          q2 += q * q;
          l2 += d * d;
        }
        const double w = k_.segment(qd, q2, l2);
        if (w == 0.0) return;
        for (int u = 0; u < D; ++u)
          for (int v = 0; v < D; ++v) out[lay_.sc + u * D + v] -= t[u * 3 + v] * w;
      });
    }
  }
};

}  // namespace

// ---- Accumulator ----------------------------------------------------------------------------

struct OutputDesc {
  std::string name, unit, description;
  std::vector<std::string> components;
  std::size_t offset = 0;
};

struct Accumulator::Impl {
  Settings s;
  Layout lay;
  std::size_t npts = 0;
  std::vector<OutputDesc> outputs;
  std::size_t nout = 0;
  std::vector<double> raw, total, block, out_sum, out_sumsq;
  std::size_t n_snap = 0, n_in_block = 0, n_blocks = 0;
  double t_first = 0.0, t_last = 0.0;

  explicit Impl(Settings settings) : s(std::move(settings)), lay(s.grid.vector_dim()) {
    s.validate();
    npts = s.grid.size();
    build_outputs();
    const auto nraw = static_cast<std::size_t>(lay.nraw);
    raw.assign(npts * nraw, 0.0);
    total.assign(npts * nraw, 0.0);
    block.assign(npts * nraw, 0.0);
    out_sum.assign(npts * nout, 0.0);
    out_sumsq.assign(npts * nout, 0.0);
  }

  void build_outputs() {
    const bool d2 = s.grid.kernel_dim() == 2;
    const auto comps = s.grid.component_names();
    std::vector<std::string> tensor;
    for (const auto& a : comps)
      for (const auto& b : comps) tensor.push_back(a + b);
    const std::string rho_u = d2 ? "kg m^-2" : "kg m^-3", mom_u = d2 ? "kg m^-1 s^-1" : "kg m^-2 s^-1",
                      st_u = d2 ? "N m^-1" : "Pa";
    auto add = [&](std::string name, std::string unit, std::string desc, std::vector<std::string> c) {
      OutputDesc o{std::move(name), std::move(unit), std::move(desc), std::move(c), nout};
      nout += o.components.size();
      outputs.push_back(std::move(o));
    };
    add("density", rho_u, "rho = sum m_i phi(r - r_i)", {"scalar"});
    add("solid_fraction", "1", d2 ? "sum pi a_i^2 phi(r - r_i) (area fraction)" : "sum 4/3 pi a_i^3 phi(r - r_i)",
        {"scalar"});
    const bool mom = s.fields.momentum || s.fields.kinetic_stress;
    if (mom) {
      add("momentum_density", mom_u, "P = sum m_i v_i phi(r - r_i)", comps);
      add("velocity", "m s^-1", "V = <P> / <rho> (mass-weighted time average); NaN where <rho> = 0", comps);
    }
    if (s.fields.contact_stress)
      add("contact_stress", st_u,
          "sigma^c_ab = -sum_contacts f_a b_b int_0^1 phi(r - r_i + s b) ds; pairs once with b = r_i - r_j, "
          "walls with b = r_i - contact point",
          tensor);
    if (s.fields.kinetic_stress) {
      const bool axi = s.grid.kind == GridKind::axisymmetric;
      add("kinetic_stress", st_u,
          !axi ? "sigma^k = -sum m_i v'_i v'_i phi, v' = v - V(r, t) of the same snapshot (Eq. 2), time-averaged"
          : s.axisymmetric_kinetic == AxisymmetricKinetic::exact
              ? "sigma^k = -sum m_i v'_i v'_i phi, v' = v - V(r, t) of the same snapshot (Eq. 2), averaged over the "
                "azimuth (V of the 3D field at each angle) and time"
              : "sigma^k = -sum m_i v'_i v'_i phi over the ring, v' = v - P_ring / rho_ring (the ring's velocity; "
                "includes rho Var_theta(V)), time-averaged",
          tensor);
      add("kinetic_stress_mean_flow", st_u, "sigma^k with v' = v - <V>, <V> the time-averaged velocity", tensor);
    }
    if (s.fields.contact_stress)
      add("contact_pressure", st_u, "-trace(sigma^c): sum of the diagonal, not divided by D; > 0 in compression",
          {"scalar"});
    if (s.fields.kinetic_stress) {
      add("kinetic_pressure", st_u, "-trace(kinetic_stress): sum of the diagonal, not divided by D", {"scalar"});
      add("kinetic_pressure_mean_flow", st_u, "-trace(kinetic_stress_mean_flow), not divided by D", {"scalar"});
    }
  }

  const OutputDesc* find(const std::string& name) const {
    for (const auto& o : outputs)
      if (o.name == name) return &o;
    return nullptr;
  }

  // Output values of one point from sums over n snapshots.
  void derive(const double* sum, double n, double* out) const {
    const int vd = lay.vd;
    const double rho = sum[lay.rho] / n;
    out[find("density")->offset] = rho;
    out[find("solid_fraction")->offset] = sum[lay.vol] / n;
    if (const auto* o = find("momentum_density")) {
      for (int a = 0; a < vd; ++a) out[o->offset + static_cast<std::size_t>(a)] = sum[lay.mom + a] / n;
      const auto* ov = find("velocity");
      for (int a = 0; a < vd; ++a)
        out[ov->offset + static_cast<std::size_t>(a)] =
            sum[lay.rho] > 0.0 ? sum[lay.mom + a] / sum[lay.rho] : std::numeric_limits<double>::quiet_NaN();
    }
    if (const auto* o = find("contact_stress")) {
      double tr = 0.0;
      for (int a = 0; a < vd * vd; ++a) out[o->offset + static_cast<std::size_t>(a)] = sum[lay.sc + a] / n;
      for (int a = 0; a < vd; ++a) tr += sum[lay.sc + a * vd + a] / n;
      out[find("contact_pressure")->offset] = -tr;
    }
    if (const auto* o = find("kinetic_stress")) {
      const auto* om = find("kinetic_stress_mean_flow");
      double tr = 0.0, trm = 0.0;
      for (int a = 0; a < vd; ++a)
        for (int b = 0; b < vd; ++b) {
          const int ab = a * vd + b;
          const double k = sum[lay.kin + ab] / n;
          const double mvv = sum[lay.mvv + ab] / n;
          const double pp = rho > 0.0 ? (sum[lay.mom + a] / n) * (sum[lay.mom + b] / n) / rho : 0.0;
          const double km = rho > 0.0 ? -(mvv - pp) : 0.0;
          out[o->offset + static_cast<std::size_t>(ab)] = k;
          out[om->offset + static_cast<std::size_t>(ab)] = km;
          if (a == b) {
            tr += k;
            trm += km;
          }
        }
      out[find("kinetic_pressure")->offset] = -tr;
      out[find("kinetic_pressure_mean_flow")->offset] = -trm;
    }
  }

  void close_block() {
    const auto nraw = static_cast<std::size_t>(lay.nraw);
    const double n = static_cast<double>(n_in_block);
    std::vector<double> tmp(nout);
    for (std::size_t k = 0; k < npts; ++k) {
      derive(&block[k * nraw], n, tmp.data());
      for (std::size_t o = 0; o < nout; ++o) {
        out_sum[k * nout + o] += tmp[o];
        out_sumsq[k * nout + o] += tmp[o] * tmp[o];
      }
    }
    std::fill(block.begin(), block.end(), 0.0);
    n_in_block = 0;
    ++n_blocks;
  }

  Prepared prep;  // reused between snapshots: no reallocation once warm
  Scratch scratch;
  void prepare(const Snapshot& snap);
  void compute(const Snapshot& snap);  // one snapshot's raw sums into `raw`
  void accumulate(const double* r, double time);
};

// The grid's bounding box in its frame (see prepare), widened by the kernel's reach h; the third
// coordinate of a planar frame is unbounded.
void reach_box(const GridSpec& g, double h, double* lo, double* hi) {
  constexpr double inf = std::numeric_limits<double>::infinity();
  for (int u = 0; u < 3; ++u) lo[u] = -inf, hi[u] = inf;
  if (g.kind == GridKind::axisymmetric) {
    const double r = g.axes[0].hi + h;
    lo[0] = lo[1] = -r;
    hi[0] = hi[1] = r;
    lo[2] = g.axes[1].lo - h;
    hi[2] = g.axes[1].hi + h;
    return;
  }
  if (g.kind == GridKind::cartesian || g.kind == GridKind::planar) {
    const int n = g.kind == GridKind::cartesian ? 3 : 2;
    for (int u = 0; u < n; ++u) {
      lo[u] = g.axes[static_cast<std::size_t>(u)].lo - h;
      hi[u] = g.axes[static_cast<std::size_t>(u)].hi + h;
    }
    return;
  }
  if (g.points.empty()) return;
  const bool planar = g.kernel_dim() == 2;
  for (int u = 0; u < (planar ? 2 : 3); ++u) lo[u] = inf, hi[u] = -inf;
  for (const Vec3& q : g.points) {
    const double x[3] = {q.x, planar ? (g.plane == Plane::xz ? q.z : q.y) : q.y, q.z};
    for (int u = 0; u < (planar ? 2 : 3); ++u) lo[u] = std::min(lo[u], x[u] - h), hi[u] = std::max(hi[u], x[u] + h);
  }
}

void Accumulator::Impl::prepare(const Snapshot& snap) {
  const std::size_t n = snap.size();
  const auto where = [&] { return fmt::format("snapshot at t = {:g} s (step {})", snap.time, snap.step); };
  if (snap.position.size() != 3 * n || snap.velocity.size() != 3 * n || snap.mass.size() != n ||
      snap.radius.size() != n)
    throw Error(fmt::format("{}: inconsistent particle arrays ({} ids, {} positions, {} velocities, {} masses, {} radii)",
                            where(), n, snap.position.size() / 3, snap.velocity.size() / 3, snap.mass.size(),
                            snap.radius.size()));
  const GridSpec& g = s.grid;
  const int kd = g.kernel_dim();
  // Map a 3D vector into the grid frame.
  auto frame = [&](const double* v, double* out, bool is_position) {
    if (g.kind == GridKind::axisymmetric) {
      out[0] = v[0] - (is_position ? g.axis_x : 0.0);
      out[1] = v[1] - (is_position ? g.axis_y : 0.0);
      out[2] = v[2];
    } else if (kd == 2) {
      out[0] = v[0];
      out[1] = g.plane == Plane::xz ? v[2] : v[1];
      out[2] = 0.0;
    } else {
      out[0] = v[0];
      out[1] = v[1];
      out[2] = v[2];
    }
  };
  Prepared& p = prep;
  p.pos.resize(3 * n);
  p.vel.resize(3 * n);
  p.mass.assign(snap.mass.begin(), snap.mass.end());
  p.volume.resize(n);
  p.n_contacts = 0;
  for (std::size_t i = 0; i < n; ++i) {
    frame(&snap.position[3 * i], &p.pos[3 * i], true);
    frame(&snap.velocity[3 * i], &p.vel[3 * i], false);
    const double a = snap.radius[i];
    p.volume[i] = kd == 2 ? pi * a * a : 4.0 / 3.0 * pi * a * a * a;
    if (!(snap.mass[i] >= 0.0) || !std::isfinite(snap.mass[i]))
      throw Error(fmt::format("{}: particle id {} has an invalid mass {:g}", where(), snap.id[i], snap.mass[i]));
    if (!(a >= 0.0) || !std::isfinite(a))
      throw Error(fmt::format("{}: particle id {} has an invalid radius {:g} m (must be finite and >= 0)", where(),
                              snap.id[i], a));
    for (int a3 = 0; a3 < 3; ++a3)
      if (!std::isfinite(snap.position[3 * i + static_cast<std::size_t>(a3)]) ||
          !std::isfinite(snap.velocity[3 * i + static_cast<std::size_t>(a3)]))
        throw Error(fmt::format("{}: particle id {} has a non-finite position or velocity", where(), snap.id[i]));
  }
  if (!s.fields.contact_stress) return;
  if (!snap.has_contacts)
    throw Error(fmt::format("{}: contact stress requested but the snapshot has no contacts (tracking data or a dump "
                            "without contacts: set fields.contact_stress = false)",
                            where()));
  // Particle ids are usually dense: a direct table then, a hash map otherwise.
  std::int64_t id_min = std::numeric_limits<std::int64_t>::max(), id_max = std::numeric_limits<std::int64_t>::min();
  for (std::int64_t id : snap.id) {
    id_min = std::min(id_min, id);
    id_max = std::max(id_max, id);
  }
  const bool dense = n > 0 && id_max - id_min < 4 * static_cast<std::int64_t>(n) + 16;
  constexpr std::size_t absent = std::numeric_limits<std::size_t>::max();
  std::vector<std::size_t> table;
  std::unordered_map<std::int64_t, std::size_t> index;
  if (dense) {
    table.assign(static_cast<std::size_t>(id_max - id_min + 1), absent);
    for (std::size_t i = 0; i < n; ++i) table[static_cast<std::size_t>(snap.id[i] - id_min)] = i;
  } else {
    index.reserve(n);
    for (std::size_t i = 0; i < n; ++i) index.emplace(snap.id[i], i);
  }
  const auto& pc = snap.pair_contacts;
  const auto& wc = snap.wall_contacts;
  if (pc.j.size() != pc.size() || pc.force.size() != 3 * pc.size() || pc.branch.size() != 3 * pc.size() ||
      wc.wall.size() != wc.size() || wc.force.size() != 3 * wc.size() || wc.point.size() != 3 * wc.size())
    throw Error(fmt::format("{}: inconsistent contact arrays", where()));
  const std::size_t nc = pc.size() + wc.size();
  if (p.ca.size() < 3 * nc) {
    p.ca.resize(3 * nc);
    p.cb.resize(3 * nc);
    p.ct.resize(9 * nc);
  }
  auto lookup = [&](std::int64_t id, const char* what, std::size_t k) {
    std::size_t found = absent;
    if (dense) {
      if (id >= id_min && id <= id_max) found = table[static_cast<std::size_t>(id - id_min)];
    } else if (auto it = index.find(id); it != index.end()) {
      found = it->second;
    }
    if (found == absent)
      throw Error(fmt::format("{}: {} contact {} refers to particle id {}, which is not in the snapshot", where(), what,
                              k, id));
    return found;
  };
  // The box, in the grid's frame, outside which a contact's segment is out of every field point's
  // reach (most of a tall packing's contacts for an outlet-region grid).
  double box_lo[3], box_hi[3];
  reach_box(s.grid, s.cutoff * s.width, box_lo, box_hi);
  auto store = [&](const double* a3, const double* b3, const double* f3, const double* br3, const char* what,
                   std::size_t k) {
    for (int u = 0; u < 3; ++u)
      if (!std::isfinite(f3[u]) || !std::isfinite(b3[u]) || !std::isfinite(br3[u]))
        throw Error(fmt::format("{}: {} contact {} has a non-finite force, branch or contact point", where(), what, k));
    double a[3], b[3];
    frame(a3, a, true);
    frame(b3, b, true);
    for (int u = 0; u < 3; ++u)
      if (std::max(a[u], b[u]) < box_lo[u] || std::min(a[u], b[u]) > box_hi[u]) return;
    const std::size_t c = p.n_contacts++;
    std::copy(a, a + 3, &p.ca[3 * c]);
    std::copy(b, b + 3, &p.cb[3 * c]);
    double f[3], br[3];
    frame(f3, f, false);
    frame(br3, br, false);
    for (int u = 0; u < 3; ++u)
      for (int v = 0; v < 3; ++v) p.ct[9 * c + static_cast<std::size_t>(u * 3 + v)] = f[u] * br[v];
  };
  for (std::size_t k = 0; k < pc.size(); ++k) {
    const std::size_t i = lookup(pc.i[k], "pair", k);
    lookup(pc.j[k], "pair", k);
    const double* a = &snap.position[3 * i];
    const double* br = &pc.branch[3 * k];
    const double b[3] = {a[0] - br[0], a[1] - br[1], a[2] - br[2]};
    store(a, b, &pc.force[3 * k], br, "pair", k);
  }
  for (std::size_t k = 0; k < wc.size(); ++k) {
    const std::size_t i = lookup(wc.id[k], "wall", k);
    const double* a = &snap.position[3 * i];
    const double* pt = &wc.point[3 * k];
    const double br[3] = {a[0] - pt[0], a[1] - pt[1], a[2] - pt[2]};
    store(a, pt, &wc.force[3 * k], br, "wall", k);
  }
}

void Accumulator::Impl::compute(const Snapshot& snap) {
  prepare(snap);
  const Prepared& p = prep;
  std::fill(raw.begin(), raw.end(), 0.0);
  const int threads = s.threads > 0 ? s.threads : omp_get_max_threads();
  if (s.kernel == KernelKind::gaussian) {
    const GaussianKernel k(s.width, s.cutoff, s.grid.kernel_dim());
    Engine<GaussianKernel>(s, k, lay).run(p, scratch, raw, threads);
  } else {
    const LucyKernel k(s.width, s.cutoff, s.grid.kernel_dim());
    Engine<LucyKernel>(s, k, lay).run(p, scratch, raw, threads);
  }
  const auto nraw = static_cast<std::size_t>(lay.nraw);
  const int vd = lay.vd;
  // Eq. 2 at the field point, -(sum m v v phi - P P / rho), unless the engine averaged it over
  // the rings (axisymmetric, exact). Done here so that a Sample carries it.
  const bool kin_done = s.grid.kind == GridKind::axisymmetric && s.fields.kinetic_stress &&
                        s.axisymmetric_kinetic == AxisymmetricKinetic::exact;
  if (!kin_done)
    for (std::size_t k = 0; k < npts; ++k) {
      double* r = &raw[k * nraw];
      const double rho = r[lay.rho];
      for (int a = 0; a < vd; ++a)
        for (int b = 0; b < vd; ++b)
          r[lay.kin + a * vd + b] = rho > 0.0 ? -(r[lay.mvv + a * vd + b] - r[lay.mom + a] * r[lay.mom + b] / rho) : 0.0;
    }
}

void Accumulator::Impl::accumulate(const double* all, double time) {
  const auto nraw = static_cast<std::size_t>(lay.nraw);
  // Finite inputs can still overflow (1e200 m/s squared): refuse the snapshot before it enters
  // any sum, so that no field is NaN and the accumulator stays usable.
  for (std::size_t k = 0; k < npts; ++k) {
    const double* r = &all[k * nraw];
    bool finite = true;
    for (std::size_t c = 0; c < nraw; ++c) finite = finite && std::isfinite(r[c]) && std::isfinite(total[k * nraw + c] + r[c]);
    if (!finite) {
      const Vec3 x = s.grid.point(k);
      throw Error(fmt::format("snapshot at t = {:g} s: the coarse-grained fields overflow at grid point ({:g}, "
                              "{:g}, {:g}) m (not finite in double precision): the snapshot's velocities, masses or "
                              "contact forces are out of any physical range",
                              time, x.x, x.y, x.z));
    }
  }
  for (std::size_t k = 0; k < npts; ++k) {
    const double* r = &all[k * nraw];
    double* tot = &total[k * nraw];
    double* blk = &block[k * nraw];
    for (std::size_t c = 0; c < nraw; ++c) {
      tot[c] += r[c];
      blk[c] += r[c];
    }
  }
  if (n_snap == 0) t_first = time;
  t_last = time;
  ++n_snap;
  if (++n_in_block == s.block_size) close_block();
}

Accumulator::Accumulator(Settings settings) : impl_(std::make_unique<Impl>(std::move(settings))) {}
Accumulator::~Accumulator() = default;
Accumulator::Accumulator(Accumulator&&) noexcept = default;
Accumulator& Accumulator::operator=(Accumulator&&) noexcept = default;

void Accumulator::add(const Snapshot& snap) {
  impl_->compute(snap);
  impl_->accumulate(impl_->raw.data(), snap.time);
}

Accumulator::Sample Accumulator::sample(const Snapshot& snap) {
  impl_->compute(snap);
  return {snap.time, impl_->raw};
}

void Accumulator::add(const Sample& sample) {
  if (sample.raw.size() != impl_->raw.size())
    throw Error(fmt::format("coarse-graining: a sample of {} values does not fit this grid ({} values)", sample.raw.size(),
                            impl_->raw.size()));
  impl_->accumulate(sample.raw.data(), sample.time);
}

Accumulator::State Accumulator::state() const {
  const Impl& m = *impl_;
  return {m.n_snap, m.n_in_block, m.n_blocks, m.t_first, m.t_last, m.total, m.block, m.out_sum, m.out_sumsq};
}

void Accumulator::restore(const State& st) {
  Impl& m = *impl_;
  auto take = [&](const std::vector<double>& from, std::vector<double>& to, const char* name) {
    if (from.empty()) {
      std::fill(to.begin(), to.end(), 0.0);
    } else if (from.size() != to.size()) {
      throw Error(fmt::format("coarse-graining state: '{}' holds {} values, these settings need {}", name, from.size(),
                              to.size()));
    } else {
      to = from;
    }
  };
  if (st.in_block >= m.s.block_size || st.in_block > st.snapshots || st.blocks * m.s.block_size + st.in_block != st.snapshots)
    throw Error(fmt::format("coarse-graining state: {} snapshots do not make {} blocks of {} and {} in the open block",
                            st.snapshots, st.blocks, m.s.block_size, st.in_block));
  take(st.total, m.total, "total");
  take(st.block, m.block, "block");
  take(st.block_sum, m.out_sum, "block_sum");
  take(st.block_sumsq, m.out_sumsq, "block_sumsq");
  m.n_snap = st.snapshots;
  m.n_in_block = st.in_block;
  m.n_blocks = st.blocks;
  m.t_first = st.time_first;
  m.t_last = st.time_last;
}
std::size_t Accumulator::snapshots() const { return impl_->n_snap; }
const Settings& Accumulator::settings() const { return impl_->s; }

FieldSet Accumulator::result() const {
  const Impl& m = *impl_;
  if (m.n_snap == 0) throw Error("coarse-graining: no snapshot was added");
  FieldSet fs;
  fs.settings = m.s;
  fs.snapshots = m.n_snap;
  fs.blocks = m.n_blocks;
  fs.time_first = m.t_first;
  fs.time_last = m.t_last;
  const auto nraw = static_cast<std::size_t>(m.lay.nraw);
  std::vector<double> means(m.npts * m.nout);
  for (std::size_t k = 0; k < m.npts; ++k) m.derive(&m.total[k * nraw], static_cast<double>(m.n_snap), &means[k * m.nout]);
  const double nb = static_cast<double>(m.n_blocks);
  for (const auto& o : m.outputs) {
    Field f;
    f.name = o.name;
    f.unit = o.unit;
    f.description = o.description;
    f.components = o.components;
    const std::size_t nc = o.components.size();
    f.mean.resize(m.npts * nc);
    f.stderr_.resize(m.npts * nc);
    for (std::size_t k = 0; k < m.npts; ++k)
      for (std::size_t c = 0; c < nc; ++c) {
        const std::size_t src = k * m.nout + o.offset + c;
        f.mean[k * nc + c] = means[src];
        if (m.n_blocks < 2) {
          f.stderr_[k * nc + c] = std::numeric_limits<double>::quiet_NaN();
        } else {
          const double mu = m.out_sum[src] / nb;
          const double var = std::max(0.0, (m.out_sumsq[src] - nb * mu * mu) / (nb - 1.0));
          f.stderr_[k * nc + c] = std::sqrt(var / nb);
        }
        // NaN means "undefined" only where documented: V where no mass reaches the point (its
        // error also where some block had none), errors with fewer than two blocks. Anything else
        // is an overflow and must not pass silently.
        const bool velocity = o.name == "velocity";
        const bool no_mass = !(m.total[k * nraw + static_cast<std::size_t>(m.lay.rho)] > 0.0);
        const bool mean_ok = std::isfinite(f.mean[k * nc + c]) || (velocity && no_mass);
        const bool err_ok = m.n_blocks < 2 || std::isfinite(f.stderr_[k * nc + c]) || velocity;
        if (!mean_ok || !err_ok) {
          const Vec3 x = m.s.grid.point(k);
          throw Error(fmt::format("coarse-graining: the {} of field '{}' is not finite at grid point ({:g}, {:g}, {:g}) m "
                                  "(the time average overflows double precision: inputs out of any physical range)",
                                  mean_ok ? "standard error" : "mean", o.name, x.x, x.y, x.z));
        }
      }
    fs.fields.push_back(std::move(f));
  }
  fs.metadata["pressure_definition"] =
      "p = -trace(sigma): minus the sum of the D diagonal components (not divided by D); positive under compression";
  fs.metadata["kinetic_stress_convention"] =
      m.s.grid.kind != GridKind::axisymmetric
          ? "kinetic_stress: V(r, t) of the same snapshot (Eq. 2); kinetic_stress_mean_flow: time-averaged V"
      : m.s.axisymmetric_kinetic == AxisymmetricKinetic::exact
          ? "kinetic_stress: V(r, t) of the same snapshot (Eq. 2), exactly averaged over the azimuth; "
            "kinetic_stress_mean_flow: the ring- and time-averaged V"
          : "kinetic_stress: the ring's velocity of the same snapshot (axisymmetric_kinetic = ring_velocity); "
            "kinetic_stress_mean_flow: the ring- and time-averaged V";
  fs.metadata["stress_sign"] = "sigma = -sum f (x) b ...: negative diagonal under compression";
  return fs;
}

FieldSet coarse_grain(const Settings& settings, const Snapshot& snap) {
  Accumulator acc(settings);
  acc.add(snap);
  return acc.result();
}

}  // namespace hourglass::cg
