#pragma once
// The effective acceleration on the silo axis (SPEC §4, paper Fig. 5): each grain's velocity in
// two snapshots dt_s apart gives a = -(v_z(t + dt_s) - v_z(t)) / dt_s, counted positive downwards so
// that free fall reads a/g = 1; samples are averaged in cubic bins of width `bin_width` (2 r_p in the
// paper) stacked along the axis from the outlet plane up. gamma = ∫_0^∞ a/g dh with h = z/R.
#include <cstddef>
#include <cstdint>
#include <deque>
#include <span>
#include <vector>

namespace hourglass::analysis {

struct AxialBinning {
  double bin_width = 0.0;  // [m] edge of the cubic (3D) or square (2D) bins
  std::size_t n_bins = 0;  // bins stacked from z_bottom upwards
  double z_bottom = 0.0;   // [m] lower face of the first bin (the outlet plane)
  double axis_x = 0.0;     // [m] the axis position (3D: x = axis_x, y = axis_y; slab: x = axis_x)
  double axis_y = 0.0;
  int dim = 3;  // 3: cubic bins |x-ax|, |y-ay| < w/2; 2: square bins in x-z, any y (the slab)
};

struct AccelerationProfile {
  std::vector<double> z;        // [m] bin centres
  std::vector<double> mean;     // [m/s^2] mean downward acceleration; NaN in an empty bin
  std::vector<double> error;    // [m/s^2] standard error of the mean; NaN with fewer than 2 samples
  std::vector<double> speed;        // [m/s] mean downward speed -v_z of the same samples (at their midpoints)
  std::vector<double> speed_error;  // [m/s] its standard error
  std::vector<std::size_t> count;
};

// Accumulates samples over many snapshot pairs. A grain is placed at the midpoint of its two
// positions (the finite difference is centred there). Grains present in only one snapshot are
// skipped, and so are grains whose displacement disagrees with their velocities by more than a bin
// width: those were re-inserted at the top between the two snapshots.
class AxialAccelerationAccumulator {
 public:
  explicit AxialAccelerationAccumulator(AxialBinning binning);

  // Positions and velocities interleaved xyz (3 per grain). Returns the number of samples added.
  std::size_t add_pair(std::span<const std::int64_t> id_a, std::span<const double> position_a,
                       std::span<const double> velocity_a, std::span<const std::int64_t> id_b,
                       std::span<const double> position_b, std::span<const double> velocity_b, double dt);

  AccelerationProfile profile() const;
  std::size_t pairs() const { return sums_.pairs; }
  std::size_t rejected() const { return sums_.rejected; }  // grains skipped as re-inserted (anywhere)
  const AxialBinning& binning() const { return binning_; }

  // The per-bin sums behind profile(), for checkpoints and for in-situ sampling (analysis/insitu).
  struct Sums {
    std::vector<double> sum, sum_sq;      // of a, a^2 per bin [m/s^2, m^2/s^4]
    std::vector<double> speed, speed_sq;  // of the downward speed -(v_a + v_b)_z / 2 and its square
    std::vector<std::size_t> count;
    std::size_t pairs = 0, rejected = 0;
  };
  const Sums& sums() const { return sums_; }
  // Takes the sums of the first n_bins bins of `s` (which may hold more bins: the lower bins of a
  // taller stack are the same bins). Throws Error when `s` holds fewer.
  void restore(const Sums& s);

 private:
  AxialBinning binning_;
  Sums sums_;
};

// The snapshot pairs of the acceleration, for a stream of snapshots: each is paired with the
// earlier one closest to dt_s before it (within 10 %). Only the snapshots of the last 1.5 dt_s
// are kept. `hourglass analyze` and the in-situ sampling both pair through this.
class SnapshotPairing {
 public:
  struct Kept {
    double time = 0.0;
    std::vector<std::int64_t> id;
    std::vector<double> position, velocity;  // 3 per grain
  };
  explicit SnapshotPairing(double dt_s) : dt_(dt_s) {}
  double dt() const { return dt_; }
  const Kept* partner(double time) const;  // nullptr when none is within 10 % of dt_s
  void keep(Kept snapshot);                // then drops the ones older than 1.5 dt_s
  const std::deque<Kept>& kept() const { return kept_; }

 private:
  double dt_;
  std::deque<Kept> kept_;
};

struct GammaOptions {
  // The integral stops at the first height from which `consecutive` successive bins all lie below
  // n_sigma times their own error: beyond it the profile is indistinguishable from zero. The cut
  // drops the true tail beyond it (a bias of about F(h_cut) times the decay length), so the
  // defaults cut late rather than early; GammaResult::tail_beyond_cut shows what the data hold there.
  double n_sigma = 1.0;
  std::size_t consecutive = 3;
};

struct GammaResult {
  double gamma = 0.0;
  double error = 0.0;           // statistical, from the bin errors (bins independent)
  double h_cut = 0.0;           // upper end of the integral [units of R]
  std::size_t bins_used = 0;
  double tail_beyond_cut = 0.0;  // trapezoid of the remaining data above h_cut (noise, shown for reference)
};

// gamma = ∫ F dh over h in [0, h_cut] by the trapezoid rule through the bin centres, with F held at
// its first bin value between h = 0 and the first centre. h, F = a/g and sigma_F as from an
// AccelerationProfile scaled by 1/R and 1/g; bins with non-finite values or errors are skipped.
// h must be finite and increase strictly (Error otherwise: reversed or shuffled bins are a mix-up).
GammaResult integrate_gamma(std::span<const double> h, std::span<const double> f, std::span<const double> sigma,
                            const GammaOptions& options = {});

// The kinetic-energy side of the paper's v dv = g R F(h) dh: (u(0)^2 - u(top)^2) / (2 g R) from the
// bins' mean downward speeds u, with u(0) the quadratic through the first three bin centres taken to
// the outlet plane and u(top) the highest bin with two samples or more. For one grain's path it equals
// the integral of a/g; for the bin means the two differ by the kinetic-stress (Reynolds) term of the
// momentum balance (docs/gamma.md).
struct SpeedIdentity {
  double gamma = 0.0, error = 0.0;
  double u_outlet = 0.0, u_outlet_error = 0.0;  // [m/s] at z = z_bottom
  double u_top = 0.0, u_top_error = 0.0;        // [m/s]
  double h_top = 0.0;                           // height of the top bin [units of R]
};
SpeedIdentity gamma_from_axis_speeds(const AccelerationProfile& profile, double g, double outlet_radius, double z_bottom);

// v_c = sqrt(2 gamma g R) and its error from gamma's.
struct OutletVelocityPrediction {
  double v = 0.0, error = 0.0;
};
OutletVelocityPrediction predicted_outlet_velocity(double gamma, double gamma_error, double g, double outlet_radius);

// gamma from measured outlet velocities across outlet radii: the one-parameter weighted fit of
// v_c^2 = 2 gamma g R. Returns {gamma, error} (error scaled by the residual scatter if chi2/dof > 1).
struct GammaFromVelocities {
  double gamma = 0.0, error = 0.0, reduced_chi2 = 0.0;
};
GammaFromVelocities gamma_from_outlet_velocities(std::span<const double> outlet_radius, std::span<const double> v,
                                                 std::span<const double> v_error, double g);

}  // namespace hourglass::analysis
