// Coarse-graining benchmark (issue 3): one snapshot of 262,144 spheres with ~1e6 contacts in the
// paper's silo (radius W = 32 r_p), coarse-grained onto the axisymmetric grid of spacing r_p / 2
// over 0 <= r <= 32 r_p, 0 <= z <= 64 r_p with every field. Prints the time per snapshot, the
// throughput in particles x grid points per second, and its scaling with w and with threads.
//
//   bench_cg [--threads 1,2] [--widths 0.5,1,2] [--repeat 3] [--contacts on|off]
//            [--integral exact|nodes] [--order n] [--reference-order n] [--dump FILE] [--compare FILE]
//
// --dump FILE writes the contact stress of the first width and thread count (raw doubles);
// --compare FILE prints its largest difference from such a file, relative to the largest
// |component|: how far a change to the engine moved the results.
//
// --reference-order n also coarse-grains the snapshot with an n-point rule and prints the largest
// difference of every contact-stress component from it, relative to the largest |component|: the
// quadrature error of the timed order.
//
// Times are per snapshot in a stream (after one warm-up snapshot): wall-clock (best of --repeat)
// and the process CPU time of that best call; on a
// shared machine the CPU time / threads is the better estimate of the wall time alone.
//
// The packing is synthetic: an FCC lattice (nearest-neighbour distance 2 r_p) filling the
// cylinder from the floor, each sphere displaced at random by up to 0.04 r_p; pairs closer than
// 2 r_p (1 + 0.01) are contacts with a compressive normal force of the order of the weight above
// and a tangential part, and spheres touching the floor or the side wall get wall contacts.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <numbers>
#include <sstream>
#include <string>
#include <unordered_map>
#include <vector>

#include "hourglass/cg/accumulator.hpp"
#include "hourglass/core/rng.hpp"

using namespace hourglass;

namespace {

double cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

Vec3 normalize_or(const Vec3& v) {
  const double n = norm(v);
  return n > 0.0 ? v / n : Vec3{1.0, 0.0, 0.0};
}

std::vector<double> parse_list(const char* s) {
  std::vector<double> v;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) v.push_back(std::stod(item));
  return v;
}

Snapshot make_packing(std::size_t n_target, double rp, double silo_radius, std::uint64_t seed) {
  Rng rng(seed);
  Snapshot s;
  s.has_contacts = true;
  const double d = 2.0 * rp;
  const double a = d * std::numbers::sqrt2;  // FCC cubic cell edge
  const double basis[4][3] = {{0, 0, 0}, {0.5, 0.5, 0}, {0.5, 0, 0.5}, {0, 0.5, 0.5}};
  const double density = 7520.0, mass = density * 4.0 / 3.0 * std::numbers::pi * rp * rp * rp;
  const int nxy = static_cast<int>(std::ceil(silo_radius / a)) + 1;
  for (int k = 0; s.size() < n_target; ++k)
    for (int j = -nxy; j <= nxy && s.size() < n_target; ++j)
      for (int i = -nxy; i <= nxy && s.size() < n_target; ++i)
        for (const auto& b : basis) {
          if (s.size() >= n_target) break;
          const double x = (i + b[0]) * a + rng.uniform(-0.04, 0.04) * rp;
          const double y = (j + b[1]) * a + rng.uniform(-0.04, 0.04) * rp;
          const double z = rp + (k + b[2]) * a + rng.uniform(-0.04, 0.04) * rp;
          if (std::hypot(x, y) > silo_radius - rp) continue;
          s.id.push_back(static_cast<std::int64_t>(s.size()));
          s.position.insert(s.position.end(), {x, y, z});
          s.velocity.insert(s.velocity.end(), {0.01 * rng.uniform(-1, 1), 0.01 * rng.uniform(-1, 1), -0.1 * rng.uniform()});
          s.angular_velocity.insert(s.angular_velocity.end(), {0.0, 0.0, 0.0});
          s.radius.push_back(rp);
          s.mass.push_back(mass);
        }
  // Cell list for the contacts.
  const double cell = 2.2 * rp;
  std::unordered_map<long long, std::vector<std::uint32_t>> cells;
  auto key = [&](int cx, int cy, int cz) { return (static_cast<long long>(cx) * 4096 + cy) * 1048576 + cz; };
  auto cidx = [&](double v) { return static_cast<int>(std::floor(v / cell)); };
  for (std::size_t i = 0; i < s.size(); ++i)
    cells[key(cidx(s.position[3 * i]), cidx(s.position[3 * i + 1]), cidx(s.position[3 * i + 2]))].push_back(
        static_cast<std::uint32_t>(i));
  const double top = [&] {
    double t = 0.0;
    for (std::size_t i = 0; i < s.size(); ++i) t = std::max(t, s.position[3 * i + 2]);
    return t;
  }();
  const double g = 9.81;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const Vec3 pi = s.pos(i);
    const int cx = cidx(pi.x), cy = cidx(pi.y), cz = cidx(pi.z);
    const double load = mass * g * (1.0 + (top - pi.z) / d);  // of the order of the weight above
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          auto it = cells.find(key(cx + dx, cy + dy, cz + dz));
          if (it == cells.end()) continue;
          for (std::uint32_t j : it->second) {
            if (j <= i) continue;
            const Vec3 br = pi - s.pos(j);
            const double dist = norm(br);
            if (dist >= d * 1.01) continue;
            const Vec3 n = br / dist;
            const Vec3 t = normalize_or(cross(n, Vec3{0.3, 0.5, 0.8}));
            const double fn = load * rng.uniform(0.2, 1.0), ft = 0.3 * fn * rng.uniform(-1.0, 1.0);
            const Vec3 f = fn * n + ft * t;
            s.pair_contacts.i.push_back(s.id[i]);
            s.pair_contacts.j.push_back(s.id[j]);
            s.pair_contacts.force.insert(s.pair_contacts.force.end(), {f.x, f.y, f.z});
            s.pair_contacts.branch.insert(s.pair_contacts.branch.end(), {br.x, br.y, br.z});
          }
        }
    const double rho = std::hypot(pi.x, pi.y);
    if (pi.z < 1.05 * rp) {
      s.wall_contacts.id.push_back(s.id[i]);
      s.wall_contacts.wall.push_back(0);
      s.wall_contacts.force.insert(s.wall_contacts.force.end(), {0.0, 0.0, load});
      s.wall_contacts.point.insert(s.wall_contacts.point.end(), {pi.x, pi.y, 0.0});
    }
    if (rho > silo_radius - 1.05 * rp) {
      const double c = pi.x / rho, sn = pi.y / rho;
      s.wall_contacts.id.push_back(s.id[i]);
      s.wall_contacts.wall.push_back(1);
      s.wall_contacts.force.insert(s.wall_contacts.force.end(), {-0.5 * load * c, -0.5 * load * sn, 0.0});
      s.wall_contacts.point.insert(s.wall_contacts.point.end(), {silo_radius * c, silo_radius * sn, pi.z});
    }
  }
  return s;
}

// The largest difference of a contact-stress field (9 components per point, axisymmetric grid
// with nr columns) from a reference, relative to the reference's largest |component|: everywhere,
// and from r = 8 r_p out (near the axis branches that pass close to it rotate their azimuth fast:
// the hardest integrands).
struct StressDifference {
  double all = 0.0, far = 0.0;
};
StressDifference stress_difference(const std::vector<double>& got, const std::vector<double>& want, std::size_t nr) {
  constexpr std::size_t ir_far = 16;  // r = 8 r_p at spacing r_p / 2
  double big = 0.0, diff = 0.0, diff_far = 0.0;
  for (std::size_t k = 0; k < want.size(); ++k) {
    big = std::max(big, std::abs(want[k]));
    diff = std::max(diff, std::abs(got[k] - want[k]));
    if ((k / 9) % nr >= ir_far) diff_far = std::max(diff_far, std::abs(got[k] - want[k]));
  }
  return {diff / big, diff_far / big};
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<double> threads{1, 2}, widths{1.0};
  int repeat = 3;
  bool with_contacts = true, nodes = false;
  int order = 0, reference_order = 0;
  std::string dump_path, compare_path;
  for (int k = 1; k + 1 < argc; k += 2) {
    const std::string opt = argv[k];
    if (opt == "--threads") threads = parse_list(argv[k + 1]);
    else if (opt == "--widths") widths = parse_list(argv[k + 1]);
    else if (opt == "--repeat") repeat = std::atoi(argv[k + 1]);
    else if (opt == "--contacts") with_contacts = std::string(argv[k + 1]) != "off";
    else if (opt == "--integral") nodes = std::string(argv[k + 1]) == "nodes";
    else if (opt == "--order") order = std::atoi(argv[k + 1]);
    else if (opt == "--reference-order") reference_order = std::atoi(argv[k + 1]);
    else if (opt == "--dump") dump_path = argv[k + 1];
    else if (opt == "--compare") compare_path = argv[k + 1];
  }
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // rows appear as they are measured
  const double rp = 1.0 / 64.0;  // the paper's d = 1/32 m
  const double silo = 32.0 * rp;
  const auto t0 = std::chrono::steady_clock::now();
  const Snapshot snap = make_packing(262144, rp, silo, 1);
  const double t_gen = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::size_t in_window = 0;
  for (std::size_t i = 0; i < snap.size(); ++i) in_window += snap.position[3 * i + 2] < 64 * rp + 3 * rp;
  std::printf("packing: %zu spheres, %zu pair + %zu wall contacts, %zu spheres within reach of the grid (%.1f s to build)\n",
              snap.size(), snap.pair_contacts.size(), snap.wall_contacts.size(), in_window, t_gen);
  std::printf("contact integral: %s, order %d\n", nodes ? "nodes" : "exact", order > 0 ? order : (nodes ? 3 : 6));
  std::printf("%8s %8s %10s %12s %12s %14s %14s\n", "w/r_p", "threads", "points", "wall [s]", "cpu [s]", "part*pts/s", "speed-up");
  for (double wf : widths) {
    double t_one = 0.0;
    for (double th : threads) {
      cg::Settings s;
      s.width = wf * rp;
      s.cutoff = 3.0;
      s.grid = cg::GridSpec::axisymmetric(cg::Axis::with_spacing(0.0, 32 * rp, rp / 2), cg::Axis::with_spacing(0.0, 64 * rp, rp / 2));
      s.threads = static_cast<int>(th);
      s.fields.contact_stress = with_contacts;
      if (nodes) s.contact_integral = cg::ContactIntegral::nodes;
      s.segment_order = order > 0 ? order : (nodes ? 3 : 6);
      double best = 1e300, best_cpu = 0.0;
      cg::Accumulator acc(s);
      acc.add(snap);  // warm-up: buffers allocated and touched, as in a stream of snapshots
      for (int r = 0; r < repeat; ++r) {
        const auto a = std::chrono::steady_clock::now();
        const double c0 = cpu_seconds();
        acc.add(snap);
        const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - a).count();
        if (t < best) {
          best = t;
          best_cpu = cpu_seconds() - c0;
        }
      }
      if (reference_order > 0 && with_contacts && th == threads.front()) {
        cg::Settings ref = s;
        ref.segment_order = reference_order;
        const cg::FieldSet a = cg::coarse_grain(s, snap), b = cg::coarse_grain(ref, snap);
        const StressDifference q =
            stress_difference(a.field("contact_stress").mean, b.field("contact_stress").mean, s.grid.axes[0].n);
        std::printf("contact stress, order %d against order %d: max |difference| / max |component| = %.2e "
                    "(%.2e from r = 8 r_p out)\n",
                    s.segment_order, reference_order, q.all, q.far);
      }
      if ((!dump_path.empty() || !compare_path.empty()) && with_contacts && th == threads.front() &&
          wf == widths.front()) {
        const std::vector<double> f = cg::coarse_grain(s, snap).field("contact_stress").mean;
        if (!dump_path.empty()) {
          std::FILE* out = std::fopen(dump_path.c_str(), "wb");
          if (!out || std::fwrite(f.data(), sizeof(double), f.size(), out) != f.size()) {
            std::fprintf(stderr, "cannot write %s\n", dump_path.c_str());
            return 1;
          }
          std::fclose(out);
        }
        if (!compare_path.empty()) {
          std::vector<double> g(f.size());
          std::FILE* in = std::fopen(compare_path.c_str(), "rb");
          if (!in || std::fread(g.data(), sizeof(double), g.size(), in) != g.size()) {
            std::fprintf(stderr, "cannot read %zu doubles from %s\n", g.size(), compare_path.c_str());
            return 1;
          }
          std::fclose(in);
          const StressDifference q = stress_difference(f, g, s.grid.axes[0].n);
          std::printf("contact stress against %s: max |difference| / max |component| = %.2e (%.2e from r = 8 r_p out)\n",
                      compare_path.c_str(), q.all, q.far);
        }
      }
      if (repeat < 1) continue;  // accuracy only
      if (th == threads.front()) t_one = best;
      const double pp = static_cast<double>(snap.size()) * static_cast<double>(s.grid.size());
      std::printf("%8.2f %8d %10zu %12.3f %12.3f %14.3e %14.2f\n", wf, static_cast<int>(th), s.grid.size(), best, best_cpu,
                  pp / best, t_one / best);
    }
  }
  return 0;
}
