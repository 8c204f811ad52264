#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <random>
#include <sstream>
#include <vector>

#include "hourglass/analysis/beverloo.hpp"
#include "hourglass/analysis/flow_rate.hpp"
#include "hourglass/analysis/statistics.hpp"
#include "hourglass/core/error.hpp"

using namespace hourglass::analysis;

namespace {
// Grains leave as a Poisson process of rate lambda after a start-up transient; the log samples the
// cumulative mass every dt_log.
std::string synthetic_log(std::mt19937_64& gen, double lambda, double mass, double t_end, double dt_log) {
  std::ostringstream out;
  out << "time,step,discharged_mass,discharged_count,column_height,kinetic_energy,contacts\n";
  std::exponential_distribution<double> wait(lambda);
  double next = 0.0;
  long count = 0;
  const double ramp = 0.5;  // the rate ramps up over the first 0.5 s
  for (double t = 0.0; t <= t_end + 1e-12; t += dt_log) {
    while (next < t) {
      // thinning makes the rate lambda * min(1, t/ramp)
      if (std::uniform_real_distribution<double>(0, 1)(gen) < std::min(1.0, next / ramp)) ++count;
      next += wait(gen);
    }
    out << t << ',' << static_cast<long>(t / 1e-6) << ',' << static_cast<double>(count) * mass << ',' << count << ",0.5,1.0,100\n";
  }
  return out.str();
}
}  // namespace

TEST(DischargeLog, ParsesByColumnName) {
  const std::string text =
      "contacts,time,step,discharged_mass,discharged_count,column_height,kinetic_energy\n"
      "10,0.0,0,0.0,0,1.0,2.0\n"
      "12,0.1,100000,0.5,4,0.99,2.1\n";
  const auto log = parse_discharge_log(text, "d.csv");
  ASSERT_EQ(log.size(), 2u);
  EXPECT_DOUBLE_EQ(log.time[1], 0.1);
  EXPECT_EQ(log.step[1], 100000);
  EXPECT_DOUBLE_EQ(log.discharged_mass[1], 0.5);
  EXPECT_DOUBLE_EQ(log.contacts[0], 10.0);
}

TEST(DischargeLog, MalformedInputNamesFileAndLine) {
  auto message = [](const std::string& text) {
    try {
      parse_discharge_log(text, "d.csv");
    } catch (const hourglass::IoError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const std::string header = "time,step,discharged_mass,discharged_count,column_height,kinetic_energy,contacts\n";
  EXPECT_NE(message(header + "0,0,0,0,1,1\n").find("d.csv: line 2"), std::string::npos);
  EXPECT_NE(message(header + "0,0,abc,0,1,1,1\n").find("'abc' is not a number"), std::string::npos);
  EXPECT_NE(message("time,step\n0,0\n").find("lacks the column"), std::string::npos);
  EXPECT_NE(message(header + "0.1,0,0,0,1,1,1\n0.1,0,0,0,1,1,1\n").find("line 3: time does not increase"),
            std::string::npos);
  EXPECT_NE(message("").find("empty"), std::string::npos);
  EXPECT_THROW(read_discharge_log("/nonexistent/discharge.csv"), hourglass::IoError);
}

TEST(FlowRate, PoissonDischargeRateAndCalibratedError) {
  const double lambda = 400.0, m = 0.12016, t_end = 2.0;
  std::mt19937_64 gen(17);
  std::vector<double> rates, errors;
  for (int trial = 0; trial < 60; ++trial) {
    const auto log = parse_discharge_log(synthetic_log(gen, lambda, m, t_end, 0.005), "synthetic");
    const auto w = steady_flow_rate(log.time, log.discharged_mass, 0.6, 0.0, 8);
    rates.push_back(w.rate);
    errors.push_back(w.error);
    EXPECT_EQ(w.block_rates.size(), 8u);
    EXPECT_DOUBLE_EQ(w.t_end, t_end);
  }
  const auto spread = mean_with_error(rates);
  const double sd = spread.error * std::sqrt(60.0);
  EXPECT_NEAR(spread.mean, lambda * m, 4 * spread.error);
  // Poisson: sd of a rate over T = 1.4 s is m sqrt(lambda / T); the regression slope is a bit noisier.
  EXPECT_NEAR(sd, m * std::sqrt(lambda / 1.4), 0.35 * m * std::sqrt(lambda / 1.4));
  EXPECT_NEAR(mean_with_error(errors).mean / sd, 1.0, 0.35);
  // Including the ramp biases the rate low: the window matters.
  const auto log = parse_discharge_log(synthetic_log(gen, lambda, m, t_end, 0.005), "synthetic");
  EXPECT_LT(steady_flow_rate(log.time, log.discharged_mass, 0.0, 0.0, 8).rate, 0.95 * lambda * m);
}

TEST(FlowRate, WindowTooShortIsAnError) {
  const std::vector<double> t = {0, 1, 2, 3, 4}, mass = {0, 1, 2, 3, 4};
  EXPECT_THROW(steady_flow_rate(t, mass, 3.5, 0.0, 8), hourglass::Error);
  EXPECT_NEAR(steady_flow_rate(t, mass, 0.0, 0.0, 2).rate, 1.0, 1e-12);
}

TEST(Beverloo, RecoversCAndKFromGeneratedData3D) {
  BeverlooSetup setup;
  setup.bulk_density = 0.6 * 7520.0;
  setup.gravity = 9.81;
  setup.grain_diameter = 1.0 / 32;
  const double c = 0.58, k = 1.5;
  std::mt19937_64 gen(23);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::vector<double> cs, ks, cerr, kerr;
  for (int trial = 0; trial < 300; ++trial) {
    std::vector<double> D, W, E;
    for (double rp_units : {8.0, 11.0, 14.0, 17.0, 20.0, 24.0}) {
      D.push_back(2.0 * rp_units * setup.grain_diameter / 2.0);
      const double w = beverloo_rate(setup, D.back(), c, k);
      E.push_back(0.02 * w);
      W.push_back(w + E.back() * noise(gen));
    }
    const auto fit = fit_beverloo(setup, D, W, E);
    cs.push_back(fit.c), ks.push_back(fit.k), cerr.push_back(fit.c_error), kerr.push_back(fit.k_error);
  }
  const auto mc = mean_with_error(cs), mk = mean_with_error(ks);
  EXPECT_NEAR(mc.mean, c, 4 * mc.error + 0.002);
  EXPECT_NEAR(mk.mean, k, 4 * mk.error + 0.01);
  // The reported errors (inflated only when chi2/dof > 1) match the scatter of repeated fits.
  const double sd_c = mc.error * std::sqrt(300.0), sd_k = mk.error * std::sqrt(300.0);
  EXPECT_NEAR(mean_with_error(cerr).mean / sd_c, 1.0, 0.25);
  EXPECT_NEAR(mean_with_error(kerr).mean / sd_k, 1.0, 0.25);
}

TEST(Beverloo, SlitFormScalesWithDepth) {
  BeverlooSetup setup;
  setup.bulk_density = 0.8 * 7500.0;  // solid fraction of a monolayer in its slab
  setup.grain_diameter = 1e-3;
  setup.dim = 2;
  setup.slab_depth = 1.1e-3;
  std::vector<double> D, W;
  for (double w : {4e-3, 6e-3, 8e-3, 12e-3, 16e-3}) {
    D.push_back(w);
    W.push_back(0.7 * setup.bulk_density * std::sqrt(9.81) * 1.1e-3 * std::pow(w - 1.2e-3, 1.5));
  }
  const auto fit = fit_beverloo(setup, D, W);
  EXPECT_NEAR(fit.c, 0.7, 1e-6);
  EXPECT_NEAR(fit.k, 1.2, 1e-5);
  EXPECT_NEAR(beverloo_rate(setup, 8e-3, 0.7, 1.2), W[2], 1e-12 * W[2]);
}

TEST(Beverloo, BadInputs) {
  BeverlooSetup setup;
  setup.bulk_density = 4500;
  setup.grain_diameter = 0.03;
  const std::vector<double> D = {0.5, 0.6}, W = {10.0, 8.0}, one = {0.5};
  EXPECT_THROW(fit_beverloo(setup, D, W), hourglass::Error);  // decreasing with D
  EXPECT_THROW(fit_beverloo(setup, one, one), hourglass::Error);
  setup.bulk_density = 0;
  EXPECT_THROW(fit_beverloo(setup, D, D), hourglass::Error);
}
