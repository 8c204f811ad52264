#pragma once
// `hourglass analyze`: everything SPEC §4 asks of a sweep, from run directories (run_info.json,
// discharge.csv, snapshots/ or the in-situ outputs insitu/) to one JSON document (docs/analysis.md
// gives its schema).
//
// Per run: coarse-grained maps on an (r, z) grid (3D: exact azimuthal average about the axis;
// slab: the x-z plane folded about the slit centre, r = |x|), axial profiles at r = 0, the
// kinetic-pressure maxima z_c(r) and their dome, the effective acceleration on the axis and gamma,
// the outlet velocity against sqrt(2 gamma g R), the steady flow rate and the bulk density.
// Error bars come from splitting the steady snapshots into consecutive blocks, each coarse-grained
// on its own: the scatter of the block results over sqrt(blocks) is the standard error.
// Across runs: the dome fit of all z_c/R, the spread of z_c(0)/R and of the contact-pressure
// gradient, the mean gamma, gamma from the outlet velocities, and the Beverloo fit.
#include <cstddef>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "hourglass/analysis/json.hpp"

namespace hourglass::analysis {

struct AnalysisSettings {
  double cg_width_rp = 1.0;        // Gaussian width w in particle radii (paper: w = r_p)
  double cg_cutoff = 3.0;          // kernel cut-off in units of w
  // Contact stress on the (r, z) grid: "exact" (the branch integral of the ring moments, split at
  // the reach edges) or "nodes" (segment_order point sources per branch; ~1e-3 of the field's
  // maximum, 4x faster: for long sweeps whose statistical errors are far larger).
  std::string contact_integral = "exact";
  int segment_order = 0;           // 0: the engine's default for that integral
  double grid_spacing_rp = 0.5;    // CG grid spacing in particle radii
  std::size_t blocks = 8;          // consecutive blocks of snapshots behind every error bar
  // Start of the steady window [s, absolute]; NaN: t_open + snapshot_start from run_info.json
  // (the first snapshot the run was asked to write).
  double t_begin = std::numeric_limits<double>::quiet_NaN();
  std::size_t max_snapshots = 0;   // 0: all snapshots in the window
  std::string kinetic_stress = "local";  // "local" (V of the same snapshot, Eq. 2) or "mean_flow"
  double maxima_z_lo_over_R = 0.1; // window searched for the kinetic-pressure maximum [R]
  double maxima_z_hi_over_R = 3.0;  // and at most 8 r_p below the free surface
  double locus_r_max_over_R = 1.2; // radii at which z_c(r) is reported [R]
  double dome_x_max = 1.0;         // dome fit over r/R <= this (within the outlet)
  // Snapshot pairs for the acceleration: Δt_s (NaN: t_d / 8 with t_d = sqrt(2 d / g)); a pair is
  // taken when its time difference is within 10% of Δt_s.
  double acceleration_dt = std::numeric_limits<double>::quiet_NaN();
  double acceleration_bin_rp = 2.0;      // bin width in particle radii (paper: 2 r_p)
  double acceleration_height_over_R = 6.0;  // bins stacked up to this height [R]
  // Axial contact-pressure gradient: band r <= this around the axis [r_p] and lower end of the
  // fitted heights [r_p] (the upper end is 8 r_p below the free surface).
  double contact_gradient_band_rp = 2.0;
  double contact_gradient_z_lo_rp = 1.0;
  double gamma_n_sigma = 1.0;
  std::size_t gamma_consecutive = 3;
  double maps_radius_rp = 16.0;    // the run whose full maps go into the JSON (nearest R)
  bool maps_for_all = false;
  int threads = 0;                 // OpenMP threads of the coarse-graining (0: default)
  // Where the fields and the acceleration come from: "auto" (a run's in-situ outputs when they
  // fit these settings, else its snapshots), "snapshots" or "insitu" (analysis/insitu.hpp).
  std::string source = "auto";
};

// Progress messages ("R08: 40/96 snapshots"), or an empty function for silence.
using ProgressFn = std::function<void(const std::string&)>;

// Analyses the run directories of one sweep. Throws Error/IoError naming the directory and file at
// fault: runs whose config.toml (or run_info.json) differ in any key but outlet.radius,
// outlet.half_width and initial.state are refused, naming the keys; so are settings out of range
// (naming the option). `warn` gets each warning (also in the document's `warnings`): unfinished runs
// (discharge.csv short of t_end, or no .sweep_done in a sweep) and every number that could not be
// computed, with the reason (null in the JSON with a `failure` string beside it).
Json analyze_sweep(const std::vector<std::string>& run_directories, const AnalysisSettings& settings,
                   const ProgressFn& progress = {}, const ProgressFn& warn = {});

// The `sweep` block from the `runs` of a document (also used on documents read back from disk).
Json summarize_sweep(const Json& document);

// Inverse-variance weighted mean of values with errors: {mean, error, reduced_chi2, n}.
Json weighted_mean(const std::vector<double>& values, const std::vector<double>& errors);

}  // namespace hourglass::analysis
