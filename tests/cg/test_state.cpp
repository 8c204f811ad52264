// The accumulator's pieces for in-situ sampling (analysis/insitu): a sample computed once and
// added to several accumulators, and the state a checkpoint keeps, restored to continue bit for bit.
#include <gtest/gtest.h>

#include <cmath>

#include "cg_test_util.hpp"
#include "hourglass/cg/accumulator.hpp"
#include "hourglass/core/error.hpp"

using namespace hourglass;
using namespace hourglass::cg;

namespace {

Settings settings(std::size_t block_size) {
  Settings s;
  s.width = 1.0;
  s.grid = GridSpec::axisymmetric(Axis{0, 6, 13}, Axis{-1, 11, 25});
  s.block_size = block_size;
  s.threads = 1;
  return s;
}

std::vector<Snapshot> stream(int n) {
  std::vector<Snapshot> out;
  for (int k = 0; k < n; ++k) {
    out.push_back(cgtest::random_snapshot(40 + k, 200, {-5.0, -5.0, 0.0}, {5.0, 5.0, 10.0}, 0.5, 1.4, 20));
    out.back().time = 0.1 * k;
  }
  return out;
}

// Means and errors equal to the bit (NaN where NaN).
void expect_identical(const FieldSet& a, const FieldSet& b) {
  ASSERT_EQ(a.fields.size(), b.fields.size());
  EXPECT_EQ(a.snapshots, b.snapshots);
  EXPECT_EQ(a.blocks, b.blocks);
  EXPECT_EQ(a.time_first, b.time_first);
  EXPECT_EQ(a.time_last, b.time_last);
  for (std::size_t f = 0; f < a.fields.size(); ++f)
    for (std::size_t k = 0; k < a.fields[f].mean.size(); ++k) {
      const double x = a.fields[f].mean[k], y = b.fields[f].mean[k];
      const double ex = a.fields[f].stderr_[k], ey = b.fields[f].stderr_[k];
      ASSERT_TRUE(x == y || (std::isnan(x) && std::isnan(y))) << a.fields[f].name << " " << k;
      ASSERT_TRUE(ex == ey || (std::isnan(ex) && std::isnan(ey))) << a.fields[f].name << " " << k;
    }
}

}  // namespace

TEST(AccumulatorState, OneSampleFeedsSeveralAccumulators) {
  const auto snaps = stream(5);
  Accumulator direct(settings(2)), shared(settings(2)), single(settings(5));
  for (const auto& s : snaps) {
    direct.add(s);
    const Accumulator::Sample sample = shared.sample(s);
    EXPECT_EQ(shared.snapshots(), single.snapshots());  // sample() adds nothing itself
    shared.add(sample);
    single.add(sample);
  }
  expect_identical(direct.result(), shared.result());
  const FieldSet one_block = single.result();
  EXPECT_EQ(one_block.blocks, 1u);
  EXPECT_EQ(one_block.field("density").mean, direct.result().field("density").mean);
  // A sample of another grid does not fit.
  Settings other = settings(1);
  other.grid = GridSpec::axisymmetric(Axis{0, 6, 7}, Axis{-1, 11, 25});
  Accumulator wrong(other);
  EXPECT_THROW(wrong.add(shared.sample(snaps[0])), Error);
}

TEST(AccumulatorState, RestoredStateContinuesBitForBit) {
  const auto snaps = stream(7);
  Accumulator whole(settings(2));
  for (const auto& s : snaps) whole.add(s);
  for (std::size_t cut : {1u, 2u, 5u}) {  // inside a block and at block ends
    Accumulator first(settings(2));
    for (std::size_t k = 0; k < cut; ++k) first.add(snaps[k]);
    const Accumulator::State st = first.state();
    EXPECT_EQ(st.snapshots, cut);
    EXPECT_EQ(st.in_block, cut % 2);
    Accumulator second(settings(2));
    second.restore(st);
    for (std::size_t k = cut; k < snaps.size(); ++k) second.add(snaps[k]);
    expect_identical(whole.result(), second.result());
  }
  // A state that does not fit the settings is refused, naming what is wrong.
  Accumulator a(settings(2));
  a.add(snaps[0]);
  Accumulator::State st = a.state();
  Accumulator b(settings(3));
  st.blocks = 1;  // 1 block of 3 + 1 in the open block is not 1 snapshot
  EXPECT_THROW(b.restore(st), Error);
  st = a.state();
  st.total.pop_back();
  try {
    b.restore(st);
    FAIL() << "a short 'total' was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("'total'"), std::string::npos) << e.what();
  }
}
