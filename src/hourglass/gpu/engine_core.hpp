#pragma once
// The device engine's steps and list build, written once over an execution policy `Exec`
// (host_exec.hpp: a serial loop over the index, the tests' path; cuda_exec.cuh: CUDA kernels and
// thrust). It follows dem::Engine step for step so that it gives the same bits as the CPU engine on
// several threads: the same cell sort (stable, from the same order), the same rebuild decisions
// (Engine::run's rule, lagged as on several threads), the same first evaluation, the same
// kernels' arithmetic (dem/ is built with -ffp-contract=off, the device with -fmad=false).
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <sstream>
#include <stdexcept>
#include <utility>
#include <vector>

#include "hourglass/dem/engine.hpp"
#include "hourglass/dem/exact_sum.hpp"
#include "hourglass/gpu/list_kernels.hpp"
#include "hourglass/gpu/step_kernels.hpp"

namespace hourglass::gpu {

template <class Exec>
class DeviceCore {
  template <class T>
  using Buf = typename Exec::template Buffer<T>;

 public:
  explicit DeviceCore(dem::EngineSettings s) : settings_(s) {}

  // The grains, walls and springs of a CPU engine's state. A current list (forces ready, no
  // rebuild pending) is taken over as it is; otherwise it is the old list whose springs the next
  // build carries, as in the CPU engine.
  void load(const dem::EngineState& st, const std::vector<dem::Wall>& walls) {
    const dem::ParticleStore& p = st.particles;
    if (p.n_owned != p.size()) throw std::runtime_error("device engine: ghost grains are not supported");
    if (walls.size() > static_cast<std::size_t>(kMaxWalls)) throw std::runtime_error("device engine: more than 32 walls");
    for (const dem::Wall& w : walls)
      if (w.kind == dem::WallKind::mesh) throw std::runtime_error("device engine: mesh walls are not supported yet");
    if (!settings_.materials.empty())
      throw std::runtime_error("device engine: several grain species or wall materials are not supported yet");
    n_ = static_cast<std::uint32_t>(p.size());
    time_ = st.time; step_ = st.step; time_origin_ = st.time_origin; step_origin_ = st.step_origin;
    rebuilds_ = st.rebuilds;
    ids_ = p.id;
    motion_.upload(p.motion.data(), n_);
    spin_.upload(p.spin.data(), n_);
    load_.upload(p.load.data(), n_);
    std::vector<dem::Wall> geo(walls.begin(), walls.end());
    n_walls_ = static_cast<int>(geo.size());
    walls_.upload(geo.data(), geo.size());
    max_inv_mass_ = 0.0;
    rmax_ = 0.0;
    for (std::size_t i = 0; i < p.size(); ++i) {
      max_inv_mass_ = std::max(max_inv_mass_, p.load[i].inv_mass);
      rmax_ = std::max(rmax_, p.motion[i].radius);
    }
    // The CPU's half list as a full one: the current list, or the old one of the next build.
    std::vector<std::uint32_t> count(n_ + 1, 0), carry(n_);
    std::vector<double> ws(static_cast<std::size_t>(n_) * static_cast<std::size_t>(n_walls_) * kHistoryWidth, 0.0);
    const bool have = st.offsets.size() == p.size() + 1;
    std::vector<std::uint32_t> off(n_ + 1, 0), par;
    std::vector<double> spr;
    if (have) {
      for (std::uint32_t i = 0; i < n_; ++i)
        for (std::uint32_t k = st.offsets[i]; k < st.offsets[i + 1]; ++k) { ++count[i]; ++count[st.partners[k]]; }
      for (std::uint32_t i = 0; i < n_; ++i) off[i + 1] = off[i] + count[i];
      par.resize(off[n_]);
      spr.assign(kHistoryWidth * static_cast<std::size_t>(off[n_]), 0.0);
      std::vector<std::uint32_t> fill(off.begin(), off.end() - 1);
      for (std::uint32_t i = 0; i < n_; ++i)
        for (std::uint32_t k = st.offsets[i]; k < st.offsets[i + 1]; ++k) {
          const std::uint32_t j = st.partners[k];
          for (const std::uint32_t a : {i, j}) {
            const std::uint32_t q = fill[a]++;
            par[q] = a == i ? j : i;
            for (int c = 0; c < kHistoryWidth; ++c) spr[kHistoryWidth * q + c] = st.pair_shear[kHistoryWidth * k + c];
          }
        }
      for (std::size_t c = 0; c < st.wall_particle.size(); ++c)
        for (int q = 0; q < kHistoryWidth; ++q)
          ws[(static_cast<std::size_t>(st.wall_particle[c]) * n_walls_ + static_cast<std::size_t>(st.wall_index[c])) * kHistoryWidth + q] =
              st.wall_shear[kHistoryWidth * c + q];
    }
    for (std::uint32_t i = 0; i < n_; ++i) carry[i] = have ? i : kNone;
    carry_map_.upload(carry.data(), carry.size());
    wall_spring_.upload(ws.data(), ws.size());
    report_.resize(1);
    // Forces of a state the CPU engine had ready are its forces; otherwise a first evaluation.
    ready_ = st.ready && have;
    if (ready_ && !st.rebuild_pending && st.ref_x.size() == n_ && st.ref_y.size() == n_ && st.ref_z.size() == n_) {
      // The CPU's list is current: the device goes on with it as the CPU engine would (no rebuild
      // of its own, so the same orientation of every pair and the same bits).
      offsets_.upload(off.data(), off.size());
      partners_.upload(par.data(), par.size());
      spring_.upload(spr.data(), spr.size());
      std::vector<double> ref(3 * static_cast<std::size_t>(n_));
      for (std::uint32_t i = 0; i < n_; ++i) { ref[3 * i] = st.ref_x[i]; ref[3 * i + 1] = st.ref_y[i]; ref[3 * i + 2] = st.ref_z[i]; }
      ref_.upload(ref.data(), ref.size());
      std::vector<std::uint32_t> mask(n_, 0);
      for (std::size_t c = 0; c < st.wall_particle.size(); ++c) mask[st.wall_particle[c]] |= 1u << st.wall_index[c];
      wall_mask_.upload(mask.data(), mask.size());
      dem::dispatch_contact_model(settings_.model, [&]<class Model>() { set_quanta<Model>(); });
      list_valid_ = true;
    } else {
      old_offsets_.upload(off.data(), off.size());
      old_partners_.upload(par.data(), par.size());
      old_spring_.upload(spr.data(), spr.size());
      have_old_ = have;
      ref_.resize(3 * static_cast<std::size_t>(n_));
      list_valid_ = false;
    }
  }

  // The grains (in the device's order, with their forces) and the list as the CPU engine keeps it
  // (half list, rows ascending), so that dem::Engine::import_state continues from here.
  dem::EngineState state() const {
    dem::EngineState st;
    st.time = time_; st.step = step_; st.time_origin = time_origin_; st.step_origin = step_origin_;
    st.rebuilds = rebuilds_;
    dem::ParticleStore& p = st.particles;
    p.id = ids_;
    p.motion.resize(n_); p.spin.resize(n_); p.load.resize(n_);
    motion_.download(p.motion.data(), n_);
    spin_.download(p.spin.data(), n_);
    load_.download(p.load.data(), n_);
    p.n_owned = n_;
    if (!list_valid_) return st;
    std::vector<double> ref(3 * static_cast<std::size_t>(n_));
    ref_.download(ref.data(), ref.size());
    st.ref_x.resize(n_); st.ref_y.resize(n_); st.ref_z.resize(n_);
    for (std::uint32_t i = 0; i < n_; ++i) { st.ref_x[i] = ref[3 * i]; st.ref_y[i] = ref[3 * i + 1]; st.ref_z[i] = ref[3 * i + 2]; }
    std::vector<std::uint32_t> off(n_ + 1), par(partners_.size()), mask(n_);
    std::vector<double> spr(spring_.size()), ws(wall_spring_.size());
    offsets_.download(off.data(), off.size());
    partners_.download(par.data(), par.size());
    spring_.download(spr.data(), spr.size());
    wall_mask_.download(mask.data(), mask.size());
    wall_spring_.download(ws.data(), ws.size());
    st.offsets.assign(n_ + 1, 0);
    for (std::uint32_t i = 0; i < n_; ++i) {
      std::vector<std::pair<std::uint32_t, std::uint32_t>> row;
      for (std::uint32_t k = off[i]; k < off[i + 1]; ++k)
        if (par[k] > i) row.emplace_back(par[k], k);
      std::sort(row.begin(), row.end());
      for (const auto& [j, k] : row) {
        st.partners.push_back(j);
        for (int c = 0; c < kHistoryWidth; ++c) st.pair_shear.push_back(spr[kHistoryWidth * k + c]);
      }
      st.offsets[i + 1] = static_cast<std::uint32_t>(st.partners.size());
      for (int w = 0; w < n_walls_; ++w) {
        if (!((mask[i] >> w) & 1u)) continue;
        st.wall_particle.push_back(i);
        st.wall_index.push_back(w);
        for (int c = 0; c < kHistoryWidth; ++c)
          st.wall_shear.push_back(ws[(static_cast<std::size_t>(i) * n_walls_ + static_cast<std::size_t>(w)) * kHistoryWidth + c]);
      }
    }
    st.ready = ready_;
    st.rebuild_pending = false;
    return st;
  }

  std::int64_t step_count() const { return step_; }
  std::int64_t rebuild_count() const { return rebuilds_; }
  double time() const { return time_; }
  std::uint32_t size() const { return n_; }

  void run(std::int64_t n) {
    dem::dispatch_contact_model(settings_.model, [&]<class Model>() { run_model<Model>(n); });
  }

 private:
  template <class Model>
  DeviceView<Model> view(double dt, const double (&g)[3]) {
    DeviceView<Model> v;
    v.n = n_;
    v.motion = motion_.data(); v.spin = spin_.data(); v.load = load_.data(); v.ref = ref_.data();
    v.offsets = offsets_.data(); v.partners = partners_.data(); v.spring = spring_.data();
    v.wall_mask = wall_mask_.data(); v.wall_spring = wall_spring_.data(); v.walls = walls_.data(); v.n_walls = n_walls_;
    v.pp = Model::make(settings_.particle); v.pw = Model::make(settings_.wall);
    v.dt = dt; v.h = 0.5 * dt;
    for (int k = 0; k < 3; ++k) v.g[k] = g[k];
    v.magic_f = sums_.force_magic(); v.magic_t = sums_.torque_magic();
    v.f_limit = sums_.force_limit(); v.t_limit = sums_.torque_limit();
    v.report = report_.data();
    return v;
  }

  template <class Model>
  void sweep(bool drift, double dt, const double (&g)[3]) {
    const DeviceView<Model> v = view<Model>(dt, g);
    if (drift) Exec::launch(n_, PrepareKernel<Model, true>{v});
    else Exec::launch(n_, PrepareKernel<Model, false>{v});
    Exec::launch(n_, ForceKernel<Model>{v});
    report_.fill_zero();
    Exec::launch(n_, KickKernel<Model>{v});
  }

  // The report of the last kicks (or prediction): one small copy from the device.
  dem::NextDrift read_report(bool& out_of_range) const {
    StepReport r{};
    report_.download(&r, 1);
    out_of_range = r.out_of_range != 0;
    return {std::bit_cast<double>(r.disp2_bits), std::bit_cast<double>(r.speed2_bits)};
  }

  void check_range(bool out_of_range) const {
    if (!out_of_range) return;
    std::ostringstream msg;
    msg << "DEM step " << step_ << " (device engine): a grain's contact force reached " << sums_.force_limit()
        << " N (or its torque " << sums_.torque_limit()
        << " N m), that of an overlap of a radius or more: grains were placed inside one another, or the time step is "
           "too long for the stiffness (the run cannot go on)";
    throw std::runtime_error(msg.str());
  }

  template <class Model>
  void ensure_ready() {
    // Known forces: a list due is built by the step loop, after the drift (as Engine::run does).
    if (ready_) return;
    rebuild<Model>();
    // First evaluation (Engine::ensure_ready): no drift, dt = 0 and no gravity in the kick, the
    // springs as they were.
    Buf<double> keep_pairs = spring_.clone(), keep_walls = wall_spring_.clone();
    const double zero[3] = {0.0, 0.0, 0.0};
    sweep<Model>(false, 0.0, zero);
    bool out = false;
    read_report(out);
    check_range(out);
    std::swap(spring_, keep_pairs);
    std::swap(wall_spring_, keep_walls);
    ready_ = true;
  }

  template <class Model>
  void run_model(std::int64_t n) {
    ensure_ready<Model>();
    if (n <= 0) return;
    const double dt = settings_.dt, skin = settings_.skin;
    const double g[3] = {settings_.gravity[0], settings_.gravity[1], settings_.gravity[2]};
    double max_disp2 = 0.0;
    if (n_ > 0) {
      report_.fill_zero();
      Exec::launch(n_, PredictKernel<Model>{view<Model>(dt, g)});
      bool out = false;
      max_disp2 = read_report(out).disp2;
    }
    // Engine::run's rule as on several threads (the CPU reference is its exact-sum mode).
    const double max_accel = std::sqrt(3.0) * dem::kLimitQuanta * sums_.force_quantum * max_inv_mass_ +
                             std::sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
    const double accel_reach = dt * dt * max_accel;
    const bool lagged = accel_reach < 0.05 * 0.5 * skin;
    std::vector<dem::NextDrift> reports(static_cast<std::size_t>(n));
    bool after_barrier = true;
    for (std::int64_t s = 0; s < n; ++s) {
      bool rebuild_now = !list_valid_;
      if (s == 0) rebuild_now |= 4.0 * max_disp2 > skin * skin;
      else if (after_barrier) rebuild_now |= 4.0 * reports[s - 1].disp2 > skin * skin;
      else {
        const dem::NextDrift& two_back = reports[s - 2];
        rebuild_now |= 2.0 * (std::sqrt(two_back.disp2) + dt * std::sqrt(two_back.speed2) + accel_reach) > skin;
      }
      if (rebuild_now) {
        const DeviceView<Model> v = view<Model>(dt, g);
        Exec::launch(n_, PrepareKernel<Model, true>{v});
        rebuild<Model>();
      }
      sweep<Model>(!rebuild_now, dt, g);
      bool out = false;
      reports[s] = read_report(out);
      check_range(out);  // per step: the CPU stops at the end of run(); a sum out of range stops both
      const bool balance_now = (step_ + s + 1) % dem::CpuScheduler::kBalanceSteps == 0;
      after_barrier = !lagged || s == 0 || rebuild_now || balance_now;
    }
    step_ += n;
    time_ = time_origin_ + static_cast<double>(step_ - step_origin_) * settings_.dt;
  }

  // The list build (dem::NeighborList::build's grid and order) and the springs' carry.
  template <class Model>
  void rebuild() {
    // The current list becomes the old one, whose springs the new list takes over.
    if (list_valid_) {
      std::swap(old_offsets_, offsets_);
      std::swap(old_partners_, partners_);
      std::swap(old_spring_, spring_);
      have_old_ = true;
    }
    set_quanta<Model>();
    const double cell = std::max(2.0 * rmax_ + settings_.skin, 1e-12);
    CellGrid grid{};
    for (int k = 0; k < 3; ++k) {
      const double span = settings_.domain_hi[k] - settings_.domain_lo[k];
      grid.dims[k] = std::clamp(static_cast<int>(std::floor(span / cell)), 1, 1 << 10);
    }
    const double kMaxCells = 64.0 * 1024 * 1024;
    const double cells = static_cast<double>(grid.dims[0]) * grid.dims[1] * grid.dims[2];
    if (cells > kMaxCells) {
      const double shrink = std::cbrt(kMaxCells / cells);
      for (int k = 0; k < 3; ++k) grid.dims[k] = std::max(1, static_cast<int>(grid.dims[k] * shrink));
    }
    for (int k = 0; k < 3; ++k) {
      grid.lo[k] = settings_.domain_lo[k];
      grid.width[k] = (settings_.domain_hi[k] - settings_.domain_lo[k]) / grid.dims[k];
    }
    const std::size_t ncell = static_cast<std::size_t>(grid.dims[0]) * grid.dims[1] * grid.dims[2];
    Buf<std::uint32_t> coord, key, order;
    coord.resize(3 * static_cast<std::size_t>(n_));
    key.resize(n_); order.resize(n_);
    int spread[3] = {0, 0, 0};
    if (n_ > 0) {
      Exec::launch(n_, CoordKernel{grid, motion_.data(), coord.data(), n_});
      for (int k = 0; k < 3; ++k)
        spread[k] = static_cast<int>(Exec::max_of(coord.data() + static_cast<std::size_t>(k) * n_, n_)) -
                    static_cast<int>(Exec::min_of(coord.data() + static_cast<std::size_t>(k) * n_, n_));
    }
    int axis[3] = {2, 1, 0};
    std::stable_sort(axis, axis + 3, [&](int a, int b) { return spread[a] > spread[b]; });
    for (int k = 0; k < 3; ++k) grid.axis[k] = axis[k];
    if (n_ > 0) {
      Exec::launch(n_, KeyKernel{grid, coord.data(), n_, key.data(), order.data()});
      Exec::stable_sort_by_key(key.data(), order.data(), n_);
    }
    // The grains in the new order; each one's old-list index for the carry.
    gather(motion_, order, 1);
    gather(spin_, order, 1);
    gather(load_, order, 1);
    gather(wall_spring_, order, static_cast<std::uint32_t>(n_walls_ * kHistoryWidth));
    Buf<std::uint32_t> prev;
    prev.resize(n_);
    if (n_ > 0) Exec::launch(n_, PrevIndexKernel{order.data(), carry_map_.data(), prev.data()});
    std::vector<std::uint32_t> order_host(n_);
    order.download(order_host.data(), n_);
    std::vector<std::int64_t> ids(n_);
    for (std::uint32_t i = 0; i < n_; ++i) ids[i] = ids_[order_host[i]];
    ids_.swap(ids);
    // Cells, then the list counted and filled.
    Buf<std::uint32_t> cell_start, cell_end, count;
    cell_start.resize(ncell); cell_end.resize(ncell);
    cell_start.fill_zero(); cell_end.fill_zero();
    count.resize(static_cast<std::size_t>(n_) + 1);
    count.fill_zero();
    wall_mask_.resize(n_);
    offsets_.resize(static_cast<std::size_t>(n_) + 1);
    std::uint32_t total = 0;
    if (n_ > 0) {
      Exec::launch(n_, CellRangeKernel{key.data(), n_, cell_start.data(), cell_end.data()});
      NeighborKernel nk{grid, motion_.data(), key.data(), cell_start.data(), cell_end.data(), settings_.skin,
                        count.data(), nullptr, nullptr, walls_.data(), n_walls_, wall_mask_.data()};
      Exec::launch(n_, nk);
      total = Exec::exclusive_scan(count.data(), offsets_.data(), static_cast<std::size_t>(n_) + 1);
      partners_.resize(total);
      nk.offsets = offsets_.data();
      nk.partners = partners_.data();
      Exec::launch(n_, nk);
    } else {
      offsets_.fill_zero();
    }
    spring_.resize(kHistoryWidth * static_cast<std::size_t>(total));
    if (n_ > 0)
      Exec::launch(n_, CarryKernel{offsets_.data(), partners_.data(), spring_.data(), prev.data(), old_offsets_.data(),
                                   old_partners_.data(), old_spring_.data(), have_old_, wall_mask_.data(),
                                   wall_spring_.data(), n_walls_});
    // At the next build this list is the old one, and its grains' indices are their own.
    std::vector<std::uint32_t> identity(n_);
    for (std::uint32_t i = 0; i < n_; ++i) identity[i] = i;
    carry_map_.upload(identity.data(), n_);
    if (n_ > 0) Exec::launch(n_, RefKernel{motion_.data(), ref_.data()});
    list_valid_ = true;
    ++rebuilds_;
  }

  template <class Model>
  void set_quanta() {
    sums_.set_quanta(std::max(Model::reference_force(Model::make(settings_.particle), rmax_),
                              Model::reference_force(Model::make(settings_.wall), rmax_)),
                     rmax_);
  }

  template <class T>
  void gather(Buf<T>& b, const Buf<std::uint32_t>& order, std::uint32_t width) {
    if (n_ == 0 || width == 0) return;
    Buf<T> out;
    out.resize(b.size());
    Exec::launch(n_, GatherKernel<T>{b.data(), out.data(), order.data(), width});
    std::swap(b, out);
  }

  dem::EngineSettings settings_;
  dem::ExactSum sums_;
  std::uint32_t n_ = 0;
  int n_walls_ = 0;
  double time_ = 0.0, time_origin_ = 0.0, max_inv_mass_ = 0.0, rmax_ = 0.0;
  std::int64_t step_ = 0, step_origin_ = 0, rebuilds_ = 0;
  bool ready_ = false, list_valid_ = false, have_old_ = false;
  std::vector<std::int64_t> ids_;
  Buf<GrainMotion> motion_;
  Buf<GrainSpin> spin_;
  Buf<GrainLoad> load_;
  Buf<double> ref_, spring_, wall_spring_, old_spring_;
  Buf<std::uint32_t> offsets_, partners_, wall_mask_, old_offsets_, old_partners_, carry_map_;
  Buf<StepReport> report_;
  Buf<dem::Wall> walls_;
};

}  // namespace hourglass::gpu
