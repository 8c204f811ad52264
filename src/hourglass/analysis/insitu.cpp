#include "hourglass/analysis/insitu.hpp"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <optional>

#include <fmt/format.h>

#include "hourglass/analysis/insitu_detail.hpp"
#include "hourglass/analysis/json.hpp"
#include "hourglass/cg/accumulator.hpp"
#include "hourglass/cg/config.hpp"
#include "hourglass/cg/output.hpp"
#include "hourglass/core/error.hpp"
#include "hourglass/io/archive.hpp"
#include "hourglass/io/config.hpp"

namespace hourglass::analysis {

namespace fs = std::filesystem;
using namespace insitu_detail;

InSituConfig read_insitu_config(const ConfigFile& file) {
  InSituConfig c;
  const ConfigSection root = file.root();
  if (root.has("cg")) {
    // Every key is read (and so checked) even with enabled = false.
    const ConfigSection cgs = root.section("cg");
    c.cg = cgs.boolean("enabled", true);
    c.settings = cg::settings_from_config(cgs, 1);
    const ConfigSection stats = cgs.section("statistics");
    c.block_size_given = stats.has("block_size");
    if (!c.block_size_given) c.blocks = static_cast<std::size_t>(stats.integer("blocks", 10, 1, 1'000'000));
    const ConfigSection out = cgs.section("output");
    c.output = out.string("path", "cg.h5");
    c.profile_csv = out.string("profile_csv", "");
    if (c.output.empty()) throw ConfigError(fmt::format("{}: must name a file", out.where("path")));
  }
  if (root.has("acceleration")) {
    const ConfigSection a = root.section("acceleration");
    c.acceleration = a.boolean("enabled", true);
    if (a.has("dt")) c.acceleration_dt = a.number("dt", 0.0, Range::positive(), "s");
    if (a.has("bin_width")) c.bin_width = a.number("bin_width", 0.0, Range::positive(), "m");
    if (a.has("height")) c.height = a.number("height", 0.0, Range::positive(), "m");
    c.acceleration_blocks = static_cast<std::size_t>(a.integer("blocks", 0, 0, 1'000'000));
  }
  return c;
}

struct InSitu::Impl {
  InSituConfig c;
  InSituRun run;
  std::size_t planned = 0, nb = 1, nba = 1;  // snapshots; CG blocks; acceleration blocks
  std::size_t samples = 0, ignored = 0;
  double seconds = 0.0;  // wall time spent sampling (all processes of the run)
  std::string fingerprint;
  // CG: the whole-run accumulator (the [cg] file) and the analysis blocks.
  std::optional<cg::Accumulator> all;
  std::optional<cg::Accumulator> open;
  std::size_t open_index = 0;
  std::vector<std::optional<cg::Accumulator::State>> done;  // complete blocks: total sums only
  std::vector<bool> written;                                // block files written by this process
  // Acceleration.
  AxialBinning binning;
  double dt_s = 0.0;
  std::optional<AxialAccelerationAccumulator> acc_all;
  std::vector<AxialAccelerationAccumulator> acc_blocks;
  std::optional<SnapshotPairing> pairing;

  cg::Settings block_settings(std::size_t b) const {
    cg::Settings s = c.settings;
    s.block_size = std::max<std::size_t>(1, block_begin(b + 1, planned, nb) - block_begin(b, planned, nb));
    return s;
  }
  std::string path(const std::string& p) const { return fs::path(p).is_absolute() ? p : run.directory + "/" + p; }
  std::string block_file(std::size_t b) const { return fmt::format("{}/cg_block_{:03d}.h5", kFolder, b); }
  void write_block(std::size_t b);
};

InSitu::InSitu(InSituConfig config, InSituRun run) : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.c = std::move(config);
  m.run = std::move(run);
  const InSituConfig& c = m.c;
  if (!c.any()) {
    if (!m.run.snapshot_files)
      throw ConfigError("key 'output.snapshot_files' = false keeps nothing of the snapshots: add a [cg] or [acceleration] "
                        "section for in-situ sampling, or set output.snapshot_interval = 0 for no snapshots");
    return;
  }
  if (!(m.run.snapshot_interval > 0.0))
    throw ConfigError("[cg] and [acceleration] sample at the snapshot times: set output.snapshot_interval > 0 "
                      "(and output.snapshot_files = false to keep no snapshot files)");
  if (c.needs_contacts() && !m.run.snapshot_contacts)
    throw ConfigError("key 'cg.fields.contact_stress' = true needs the contacts at the snapshot times: set "
                      "output.snapshot_contacts = true, or cg.fields.contact_stress = false");
  m.planned = m.run.planned;
  std::string cg_desc = "none", acc_desc = "none";
  if (c.cg) {
    m.c.settings.block_size = c.block_size_given ? c.settings.block_size : std::max<std::size_t>(1, m.planned / c.blocks);
    m.nb = c.block_size_given ? std::max<std::size_t>(1, m.planned / m.c.settings.block_size) : c.blocks;
    if (m.c.settings.threads == 0) m.c.settings.threads = m.run.threads;
    m.all.emplace(m.c.settings);
    m.done.resize(m.nb);
    m.written.assign(m.nb, false);
    cg_desc = describe(m.c.settings, m.nb);
  }
  if (c.acceleration) {
    const double rp = m.run.particle_radius;
    // The defaults of `hourglass analyze`, computed as it does.
    m.dt_s = std::isfinite(c.acceleration_dt) ? c.acceleration_dt : std::sqrt(2.0 * 2.0 * rp / m.run.gravity) / 8.0;
    if (!std::isfinite(m.dt_s) || !(m.dt_s > 0.0))
      throw ConfigError("acceleration.dt: the default t_d / 8 needs gravity > 0; give acceleration.dt");
    m.binning.bin_width = std::isfinite(c.bin_width) ? c.bin_width : 2.0 * rp;
    const double height = std::isfinite(c.height) ? c.height : 6.0 * m.run.outlet;
    // A run that samples nothing (a fill: run.discharge_time = 0) is not held to what sampling needs.
    if (!(height > 0.0) && m.planned > 0)
      throw ConfigError("acceleration.height: the default 6 R is 0 (the outlet is closed); give acceleration.height");
    m.binning.n_bins = std::max<std::size_t>(1, static_cast<std::size_t>(std::ceil(height / m.binning.bin_width)));
    m.binning.dim = m.run.slab ? 2 : 3;
    // Pairs are snapshots within 10 % of dt apart: some multiple of the interval must be.
    const double step = std::max(1.0, std::round(m.run.snapshot_interval / m.run.dt)) * m.run.dt;
    const double k = std::max(1.0, std::round(m.dt_s / step));
    if (!(std::abs(k * step - m.dt_s) < 0.1 * m.dt_s) && m.planned > 0)
      throw ConfigError(fmt::format("acceleration.dt = {:g} s: no two snapshots ({:g} s apart) are within 10 % of it; "
                                    "give a multiple of output.snapshot_interval", m.dt_s, step));
    m.nba = c.acceleration_blocks > 0 ? c.acceleration_blocks : (c.cg ? m.nb : 8);
    m.acc_all.emplace(m.binning);
    m.acc_blocks.assign(m.nba, AxialAccelerationAccumulator(m.binning));
    m.pairing.emplace(m.dt_s);
    acc_desc = fmt::format("dt {:.17g} bin {:.17g} bins {} dim {} blocks {}", m.dt_s, m.binning.bin_width,
                           m.binning.n_bins, m.binning.dim, m.nba);
  }
  m.fingerprint = fmt::format("planned {}; cg: {}; acceleration: {}", m.planned, cg_desc, acc_desc);
}

InSitu::~InSitu() = default;

bool InSitu::active() const { return impl_->c.any(); }
std::size_t InSitu::samples() const { return impl_->samples; }

void InSitu::clear_outputs() const {
  std::error_code ec;
  fs::remove_all(impl_->run.directory + "/" + kFolder, ec);
  if (ec) throw IoError(fmt::format("cannot remove the in-situ outputs of an earlier run in '{}': {}", impl_->run.directory,
                                    ec.message()));
}

void InSitu::add(const Snapshot& snap) {
  Impl& m = *impl_;
  if (!active()) return;
  if (m.samples >= m.planned) {  // not in the plan (the plan is the run's own schedule)
    ++m.ignored;
    return;
  }
  const auto t0 = std::chrono::steady_clock::now();
  const std::size_t k = m.samples;
  if (m.c.cg) {
    const cg::Accumulator::Sample sample = m.all->sample(snap);
    m.all->add(sample);
    const std::size_t b = block_of(k, m.planned, m.nb);
    if (!m.open || m.open_index != b) {
      m.open.emplace(m.block_settings(b));
      m.open_index = b;
    }
    m.open->add(sample);
    if (k + 1 == block_begin(b + 1, m.planned, m.nb)) {
      cg::Accumulator::State st = m.open->state();
      st.block.clear();
      st.block_sum.clear();
      st.block_sumsq.clear();
      m.done[b] = std::move(st);
      m.open.reset();
      m.write_block(b);
    }
  }
  if (m.c.acceleration) {
    if (const auto* p = m.pairing->partner(snap.time)) {
      const double dt = snap.time - p->time;
      m.acc_all->add_pair(p->id, p->position, p->velocity, snap.id, snap.position, snap.velocity, dt);
      m.acc_blocks[block_of(k, m.planned, m.nba)].add_pair(p->id, p->position, p->velocity, snap.id, snap.position,
                                                           snap.velocity, dt);
    }
    m.pairing->keep({snap.time, snap.id, snap.position, snap.velocity});
  }
  ++m.samples;
  m.seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

void InSitu::Impl::write_block(std::size_t b) {
  cg::Accumulator acc(block_settings(b));
  acc.restore(*done[b]);
  cg::FieldSet f = acc.result();
  f.metadata["input_format"] = "hourglass run (in-situ)";
  f.metadata["input"] = run.directory;
  f.metadata["insitu_block"] = fmt::format("{} of {}", b, nb);
  std::error_code ec;
  fs::create_directories(run.directory + "/" + kFolder, ec);
  cg::write_fields(f, path(block_file(b)));
  written[b] = true;
}

void InSitu::write_outputs() {
  Impl& m = *impl_;
  if (!active() || m.samples == 0) return;
  std::error_code ec;
  fs::create_directories(m.run.directory + "/" + kFolder, ec);
  if (ec) throw IoError(fmt::format("cannot create '{}/{}': {}", m.run.directory, kFolder, ec.message()));
  Json man = Json::object();
  man.set("format", "hourglass-insitu");
  man.set("version", 1);
  man.set("snapshots", m.samples);
  man.set("snapshots_planned", m.planned);
  man.set("complete", m.samples == m.planned);
  man.set("snapshots_ignored", m.ignored);
  man.set("sampling_seconds", m.seconds);
  man.set("seconds_per_snapshot", m.seconds / static_cast<double>(m.samples));
  if (m.c.cg) {
    cg::FieldSet f = m.all->result();
    f.metadata["input_format"] = "hourglass run (in-situ)";
    f.metadata["input"] = m.run.directory;
    f.metadata["config"] = m.run.deck;
    cg::write_fields(f, m.path(m.c.output));
    if (!m.c.profile_csv.empty()) cg::write_profile_csv(f, m.path(m.c.profile_csv));
    Json cgj = Json::object();
    cgj.set("fields", m.c.output);
    if (!m.c.profile_csv.empty()) cgj.set("profile_csv", m.c.profile_csv);
    cgj.set("blocks", m.nb);
    Json files = Json::array(), counts = Json::array();
    for (std::size_t b = 0; b < m.nb; ++b) {
      if (m.done[b] && !m.written[b]) m.write_block(b);
      files.push_back(m.done[b] ? Json(m.block_file(b)) : Json());
      counts.push_back(block_begin(b + 1, m.planned, m.nb) - block_begin(b, m.planned, m.nb));
    }
    cgj.set("block_files", files);
    cgj.set("block_snapshots", counts);
    man.set("cg", cgj);
  }
  if (m.c.acceleration) {
    const std::string file = std::string(kFolder) + "/acceleration.h5";
    write_acceleration_file(m.path(file), m.binning, m.dt_s, m.samples, *m.acc_all, m.acc_blocks);
    Json a = Json::object();
    a.set("file", file);
    a.set("dt", m.dt_s);
    a.set("bin_width", m.binning.bin_width);
    a.set("bins", m.binning.n_bins);
    a.set("blocks", m.nba);
    a.set("pairs", m.acc_all->pairs());
    man.set("acceleration", a);
  }
  write_json_file(m.run.directory + "/" + kFolder + "/insitu.json", man);
}

// ---- checkpoints ----

void InSitu::save(ArchiveWriter& w) const {
  const Impl& m = *impl_;
  if (!active()) return;
  w.put_string("insitu/format", kStateFormat);
  w.put_string("insitu/fingerprint", m.fingerprint);
  w.put_scalar("insitu/samples", static_cast<std::int64_t>(m.samples));
  w.put_scalar("insitu/ignored", static_cast<std::int64_t>(m.ignored));
  w.put_scalar("insitu/seconds", m.seconds);
  if (m.c.cg) {
    put_state(w, "insitu/cg/all", m.all->state());
    for (std::size_t b = 0; b < m.nb; ++b)
      if (m.done[b]) put_state(w, fmt::format("insitu/cg/block_{}", b), *m.done[b]);
    w.put_scalar("insitu/cg/open", m.open ? static_cast<std::int64_t>(m.open_index) : std::int64_t{-1});
    if (m.open) put_state(w, "insitu/cg/open_state", m.open->state());
  }
  if (m.c.acceleration) {
    put_sums(w, "insitu/acceleration/all", m.acc_all->sums());
    for (std::size_t b = 0; b < m.nba; ++b) put_sums(w, fmt::format("insitu/acceleration/block_{}", b), m.acc_blocks[b].sums());
    const auto& kept = m.pairing->kept();
    w.put_scalar("insitu/acceleration/kept", static_cast<std::int64_t>(kept.size()));
    for (std::size_t q = 0; q < kept.size(); ++q) put_kept(w, fmt::format("insitu/acceleration/kept_{}", q), kept[q]);
  }
}

void InSitu::restore(const std::string& checkpoint, bool sampling_started) {
  Impl& m = *impl_;
  if (!active()) return;  // a deck that dropped its [cg]: the run goes on without sampling
  const ArchiveReader r(checkpoint);
  if (!r.contains("insitu/format")) {
    if (sampling_started)
      throw ConfigError(fmt::format("--resume: checkpoint '{}' has no in-situ sampling state but was written after the "
                                    "first snapshot time; [cg] / [acceleration] cannot be added to a run under way",
                                    checkpoint));
    return;
  }
  if (r.string("insitu/format") != kStateFormat)
    throw IoError(fmt::format("checkpoint '{}': in-situ state of an unknown format '{}'", checkpoint, r.string("insitu/format")));
  const std::string stored = r.string("insitu/fingerprint");
  if (stored != m.fingerprint)
    throw ConfigError(fmt::format("--resume: the in-situ settings ([cg], [acceleration], output.snapshot_*) differ from "
                                  "those of checkpoint '{}'\n  checkpoint: {}\n  this deck:  {}", checkpoint, stored,
                                  m.fingerprint));
  m.samples = static_cast<std::size_t>(r.scalar_int64("insitu/samples"));
  m.ignored = static_cast<std::size_t>(r.scalar_int64("insitu/ignored"));
  m.seconds = r.scalar_double("insitu/seconds");
  try {
    if (m.c.cg) {
      m.all->restore(get_state(r, "insitu/cg/all"));
      for (std::size_t b = 0; b < m.nb; ++b) {
        const std::string p = fmt::format("insitu/cg/block_{}", b);
        if (r.contains(p + "/snapshots")) m.done[b] = get_state(r, p);
      }
      const std::int64_t open = r.scalar_int64("insitu/cg/open");
      if (open >= 0) {
        m.open_index = static_cast<std::size_t>(open);
        m.open.emplace(m.block_settings(m.open_index));
        m.open->restore(get_state(r, "insitu/cg/open_state"));
      }
    }
    if (m.c.acceleration) {
      m.acc_all->restore(get_sums(r, "insitu/acceleration/all"));
      for (std::size_t b = 0; b < m.nba; ++b) m.acc_blocks[b].restore(get_sums(r, fmt::format("insitu/acceleration/block_{}", b)));
      const std::int64_t kept = r.scalar_int64("insitu/acceleration/kept");
      for (std::int64_t q = 0; q < kept; ++q) m.pairing->keep(get_kept(r, fmt::format("insitu/acceleration/kept_{}", q)));
    }
  } catch (const IoError&) {
    throw;
  } catch (const Error& e) {
    throw IoError(fmt::format("checkpoint '{}': in-situ state does not fit: {}", checkpoint, e.what()));
  }
}

}  // namespace hourglass::analysis
