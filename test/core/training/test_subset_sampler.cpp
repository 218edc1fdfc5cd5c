#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <set>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/geometry/pose_bins.h"
#include "pose_aware_depth/core/training/subset_sampler.h"
#include "../support/synthetic_floor.h"

namespace pad = pose_aware_depth;

namespace {

using pad::test_support::kDeg;
using pad::test_support::unit;

pad::PoseSample row(std::int64_t id, double pitch_deg, double roll_deg, double height_m,
                    int scene = 0) {
  pad::PoseSample s;
  s.id = id;
  s.scene_id = scene;
  s.position = Eigen::Vector3d(0.1 * static_cast<double>(id % 13), 0.0, height_m);
  s.pitch = pitch_deg * kDeg;
  s.roll = roll_deg * kDeg;
  return s;
}

// A biased pool like a natural capture: pitch ~ 90 deg with a long tail, roll small, height ~1.5 m.
std::vector<pad::PoseSample> biasedPool(int n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<pad::PoseSample> pool;
  for (int i = 0; i < n; ++i) {
    // Sum of three uniforms: a bell over [60, 120] deg centred on 90; every tenth row anywhere in
    // [30, 150) deg.
    const double pitch = (i % 10 == 0) ? 30.0 + 120.0 * unit(rng)
                                       : 60.0 + 20.0 * (unit(rng) + unit(rng) + unit(rng));
    const double roll = -8.0 + 16.0 * unit(rng);
    const double height = 1.2 + 0.6 * unit(rng);
    pool.push_back(row(i, pitch, roll, height, i % 40));
  }
  return pool;
}

// Every (pitch, roll, height) bin of pitch 60..120 deg, roll -10..10 deg, height 1.0..1.5 m holds
// `per_leaf` rows, placed off the bin edges.
std::vector<pad::PoseSample> gridPool(int per_leaf) {
  std::vector<pad::PoseSample> pool;
  std::int64_t id = 0;
  for (int p = 6; p < 12; ++p) {
    for (int r = -2; r < 2; ++r) {
      for (int h = 10; h < 15; ++h) {
        for (int k = 0; k < per_leaf; ++k) {
          const double f = 0.1 + 0.8 * (k + 0.5) / per_leaf;
          pool.push_back(row(id++, (p + f) * 10.0, (r + f) * 5.0, (h + f) * 0.1));
        }
      }
    }
  }
  return pool;
}

std::vector<std::int64_t> ids(const std::vector<pad::PoseSample>& rows) {
  std::vector<std::int64_t> out;
  for (const auto& r : rows) out.push_back(r.id);
  return out;
}

std::map<int, int> countByBin(const std::vector<pad::PoseSample>& rows, pad::PoseAxis axis) {
  std::map<int, int> c;
  for (const auto& r : rows) {
    const pad::CameraPose p = r.prior();
    ++c[pad::poseBin(axis, axis == pad::PoseAxis::kPitch  ? p.pitch
                           : axis == pad::PoseAxis::kRoll ? p.roll
                                                          : p.height)];
  }
  return c;
}

template <typename F>
std::string errorOf(F f) {
  try {
    f();
  } catch (const pad::InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(SubsetSampler, RngIsTheStandardMt19937_64) {
  // The standard fixes the 10000th output of a default-constructed mt19937_64.
  std::mt19937_64 rng;
  rng.discard(9999);
  EXPECT_EQ(rng(), 9981545732273789042ULL);
}

TEST(SubsetSampler, DrawIndexBelow) {
  std::mt19937_64 rng(1);
  EXPECT_THROW(pad::drawIndexBelow(rng, 0), pad::InputError);
  for (int i = 0; i < 100; ++i) EXPECT_EQ(pad::drawIndexBelow(rng, 1), 0u);
  // 60000 draws over [0, 3): each count is Binomial(60000, 1/3), sd ~115. Bound 5 sd = 600.
  int counts[3] = {0, 0, 0};
  for (int i = 0; i < 60000; ++i) {
    const auto x = pad::drawIndexBelow(rng, 3);
    ASSERT_LT(x, 3u);
    ++counts[x];
  }
  for (int c : counts) EXPECT_NEAR(c, 20000, 600);
  // Near 2^64 the rejection matters: n = 2^63 + 1 rejects just under half of all words, and every
  // result is still below n.
  const std::uint64_t n = (std::uint64_t{1} << 63) + 1;
  for (int i = 0; i < 1000; ++i) ASSERT_LT(pad::drawIndexBelow(rng, n), n);
}

TEST(SubsetSampler, ParseKind) {
  EXPECT_EQ(pad::parseSubsetKind("natural"), pad::SubsetKind::kNatural);
  EXPECT_EQ(pad::parseSubsetKind("uniform"), pad::SubsetKind::kUniform);
  EXPECT_EQ(pad::parseSubsetKind("restricted"), pad::SubsetKind::kRestricted);
  for (auto k : {pad::SubsetKind::kNatural, pad::SubsetKind::kUniform, pad::SubsetKind::kRestricted}) {
    EXPECT_EQ(pad::parseSubsetKind(pad::subsetKindName(k)), k);
  }
  const std::string msg = errorOf([] { pad::parseSubsetKind("Uniform "); });
  EXPECT_NE(msg.find("'Uniform '"), std::string::npos) << msg;
  EXPECT_NE(msg.find("natural, uniform, restricted"), std::string::npos) << msg;
  EXPECT_THROW(pad::parseSubsetKind(""), pad::InputError);
}

TEST(SubsetSampler, DeterministicPerSeed) {
  const auto pool = biasedPool(5000, 11);
  for (auto kind : {pad::SubsetKind::kNatural, pad::SubsetKind::kUniform}) {
    const auto a = ids(pad::sampleSubset(pool, kind, 300, 42));
    const auto b = ids(pad::sampleSubset(pool, kind, 300, 42));
    const auto c = ids(pad::sampleSubset(pool, kind, 300, 43));
    EXPECT_EQ(a, b) << pad::subsetKindName(kind);
    EXPECT_NE(a, c) << pad::subsetKindName(kind);
    EXPECT_EQ(a.size(), 300u);
    EXPECT_TRUE(std::is_sorted(a.begin(), a.end()));  // pool order (ids ascend in this pool)
    EXPECT_EQ(std::set<std::int64_t>(a.begin(), a.end()).size(), a.size());  // no repeats
  }
  std::vector<pad::PoseSample> r_pool = pool;
  for (int i = 0; i < 200; ++i) r_pool.push_back(row(10000 + i, 90.0 + (i % 9) - 4, (i % 7) - 3, 1.5));
  const auto a = ids(pad::sampleSubset(r_pool, pad::SubsetKind::kRestricted, 50, 5));
  EXPECT_EQ(a, ids(pad::sampleSubset(r_pool, pad::SubsetKind::kRestricted, 50, 5)));
  EXPECT_NE(a, ids(pad::sampleSubset(r_pool, pad::SubsetKind::kRestricted, 50, 6)));
  // The rows come back whole, not just their ids.
  const auto rows = pad::sampleSubset(pool, pad::SubsetKind::kNatural, 10, 1);
  for (const auto& r : rows) {
    const auto& original = pool[static_cast<std::size_t>(r.id)];
    EXPECT_EQ(r.scene_id, original.scene_id);
    EXPECT_EQ(r.pitch, original.pitch);
    EXPECT_EQ(r.roll, original.roll);
    EXPECT_EQ(r.position, original.position);
  }
}

TEST(SubsetSampler, PinnedOutputGuardsPortability) {
  // Pinned from this implementation (not derived independently): if it changes, every subset a user
  // drew with a given seed changes too, which needs a conscious decision and a note.
  const auto pool = gridPool(1);  // 120 rows, ids 0..119
  const auto natural = ids(pad::sampleSubset(pool, pad::SubsetKind::kNatural, 6, 2021));
  const auto uniform = ids(pad::sampleSubset(pool, pad::SubsetKind::kUniform, 6, 2021));
  const std::vector<std::int64_t> kNatural = {12, 32, 33, 76, 89, 109},
                                   kUniform = {9, 24, 43, 78, 90, 112};
  EXPECT_EQ(natural, kNatural);
  EXPECT_EQ(uniform, kUniform);
}

TEST(SubsetSampler, NaturalKeepsThePoolsPitchDistribution) {
  const auto pool = biasedPool(20000, 3);
  const auto pool_counts = countByBin(pool, pad::PoseAxis::kPitch);
  const int n = 2000;
  // Pearson chi-square of the subset's pitch-bin counts against the pool's proportions, over bins
  // whose expected count is >= 5 (the rest pooled into one cell). Here all 12 pitch bins (30..150
  // deg) expect >= 15 rows, so 11 degrees of freedom; the 0.1 % critical value for 11 dof is 31.26.
  // Measured over seeds 1..20: chi2 between 3.7 and 22.3 (mean ~12). Bound 31.3. The Uniform subset
  // of the same pool, for contrast, measured 9163.
  auto chi2 = [&](const std::vector<pad::PoseSample>& subset) {
    const auto sub_counts = countByBin(subset, pad::PoseAxis::kPitch);
    double stat = 0.0, rest_expected = 0.0, rest_observed = 0.0;
    for (const auto& [bin, c] : pool_counts) {
      const double expected = n * static_cast<double>(c) / pool.size();
      const auto it = sub_counts.find(bin);
      const double observed = it == sub_counts.end() ? 0.0 : it->second;
      if (expected >= 5.0) {
        stat += (observed - expected) * (observed - expected) / expected;
      } else {
        rest_expected += expected;
        rest_observed += observed;
      }
    }
    if (rest_expected > 0.0) {
      stat += (rest_observed - rest_expected) * (rest_observed - rest_expected) / rest_expected;
    }
    return stat;
  };
  double worst = 0.0;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    const double s = chi2(pad::sampleSubset(pool, pad::SubsetKind::kNatural, n, seed));
    worst = std::max(worst, s);
    EXPECT_LT(s, 31.3) << "seed " << seed;
  }
  RecordProperty("natural_chi2_worst", std::to_string(worst));
  EXPECT_GT(chi2(pad::sampleSubset(pool, pad::SubsetKind::kUniform, n, 1)), 1000.0);
}

TEST(SubsetSampler, UniformEqualCountsPerBinLevel) {
  const auto pool = gridPool(30);  // 6 pitch x 4 roll x 5 height bins x 30 rows = 3600
  // 600 = 6 x 100 = 6 x 4 x 25 = 6 x 4 x 5 x 5: exactly equal at every level.
  const auto exact = pad::sampleSubset(pool, pad::SubsetKind::kUniform, 600, 9);
  ASSERT_EQ(exact.size(), 600u);
  for (const auto& [bin, c] : countByBin(exact, pad::PoseAxis::kPitch)) EXPECT_EQ(c, 100) << bin;
  for (const auto& [bin, c] : countByBin(exact, pad::PoseAxis::kRoll)) EXPECT_EQ(c, 150) << bin;
  for (const auto& [bin, c] : countByBin(exact, pad::PoseAxis::kHeight)) EXPECT_EQ(c, 120) << bin;

  // 607 does not divide: pitch bins within 1 of each other, and inside every pitch bin its roll
  // bins within 1, and inside every (pitch, roll) its height bins within 1.
  for (std::uint64_t seed : {1, 2, 3}) {
    const auto s = pad::sampleSubset(pool, pad::SubsetKind::kUniform, 607, seed);
    ASSERT_EQ(s.size(), 607u);
    std::map<int, int> pitch;
    std::map<std::pair<int, int>, int> roll;
    std::map<std::tuple<int, int, int>, int> leaf;
    for (const auto& r : s) {
      const int p = pad::poseBin(pad::PoseAxis::kPitch, r.pitch);
      const int q = pad::poseBin(pad::PoseAxis::kRoll, r.roll);
      const int h = pad::poseBin(pad::PoseAxis::kHeight, r.position.z());
      ++pitch[p];
      ++roll[{p, q}];
      ++leaf[{p, q, h}];
    }
    ASSERT_EQ(pitch.size(), 6u);
    int lo = 1 << 30, hi = 0;
    for (const auto& kv : pitch) lo = std::min(lo, kv.second), hi = std::max(hi, kv.second);
    EXPECT_LE(hi - lo, 1) << "seed " << seed;
    EXPECT_EQ(lo, 101);  // 607 = 6 x 101 + 1
    for (const auto& [p, n_p] : pitch) {
      int rlo = 1 << 30, rhi = 0, sum = 0;
      for (int q = -2; q < 2; ++q) {
        const int c = roll[{p, q}];
        rlo = std::min(rlo, c), rhi = std::max(rhi, c), sum += c;
        int hlo = 1 << 30, hhi = 0, hsum = 0;
        for (int h = 10; h < 15; ++h) {
          const int x = leaf[{p, q, h}];
          hlo = std::min(hlo, x), hhi = std::max(hhi, x), hsum += x;
        }
        EXPECT_LE(hhi - hlo, 1);
        EXPECT_EQ(hsum, c);
      }
      EXPECT_LE(rhi - rlo, 1);
      EXPECT_EQ(sum, n_p);
    }
  }
  // Asking for the whole pool returns it all.
  EXPECT_EQ(pad::sampleSubset(pool, pad::SubsetKind::kUniform, 3600, 1).size(), 3600u);
}

TEST(SubsetSampler, UniformRedistributesWhatShortBinsCannotGive) {
  // Pitch bin 6 ([60, 70) deg) keeps only 10 rows; bins 7..11 have 600 each.
  std::vector<pad::PoseSample> pool;
  for (const auto& r : gridPool(30)) {
    if (pad::poseBin(pad::PoseAxis::kPitch, r.pitch) != 6 || r.id % 60 == 0) pool.push_back(r);
  }
  ASSERT_EQ(countByBin(pool, pad::PoseAxis::kPitch)[6], 10);
  // 510 over 6 bins would be 85 each; bin 6 gives its 10 and the other five share 500: 100 each.
  const auto s = pad::sampleSubset(pool, pad::SubsetKind::kUniform, 510, 4);
  const auto c = countByBin(s, pad::PoseAxis::kPitch);
  EXPECT_EQ(c.at(6), 10);
  for (int p = 7; p < 12; ++p) EXPECT_EQ(c.at(p), 100) << p;

  // Two levels down: in pitch bin 9 only roll bin -2 is short (3 rows); its siblings absorb the
  // rest. 4 pitch bins... keep it simple: a pool of only pitch bin 9, roll bins -2..1.
  std::vector<pad::PoseSample> one_pitch;
  for (const auto& r : gridPool(30)) {
    if (pad::poseBin(pad::PoseAxis::kPitch, r.pitch) != 9) continue;
    if (pad::poseBin(pad::PoseAxis::kRoll, r.roll) == -2 && r.id % 50 != 0) continue;
    one_pitch.push_back(r);
  }
  const auto roll_pool = countByBin(one_pitch, pad::PoseAxis::kRoll);
  ASSERT_EQ(roll_pool.at(-2), 3);
  // 93 over 4 roll bins: roll -2 gives 3, the other three share 90 -> 30 each.
  const auto s2 = pad::sampleSubset(one_pitch, pad::SubsetKind::kUniform, 93, 8);
  const auto c2 = countByBin(s2, pad::PoseAxis::kRoll);
  EXPECT_EQ(c2.at(-2), 3);
  for (int q = -1; q < 2; ++q) EXPECT_EQ(c2.at(q), 30) << q;

  // A biased pool: the uniform subset is much flatter over pitch than the natural one.
  const auto biased = biasedPool(20000, 5);
  const auto nat = countByBin(pad::sampleSubset(biased, pad::SubsetKind::kNatural, 1200, 1),
                              pad::PoseAxis::kPitch);
  const auto uni = countByBin(pad::sampleSubset(biased, pad::SubsetKind::kUniform, 1200, 1),
                              pad::PoseAxis::kPitch);
  auto spread = [](const std::map<int, int>& m) {
    int lo = 1 << 30, hi = 0;
    for (const auto& kv : m) lo = std::min(lo, kv.second), hi = std::max(hi, kv.second);
    return hi - lo;
  };
  // Pool: 12 pitch bins 30..150 deg, the smallest with ~130 rows (> 100 = 1200 / 12), so the
  // uniform subset is flat to within 1.
  EXPECT_EQ(uni.size(), 12u);
  EXPECT_LE(spread(uni), 1);
  EXPECT_GT(spread(nat), 200);
}

TEST(SubsetSampler, RestrictedRanges) {
  std::vector<pad::PoseSample> pool = biasedPool(3000, 21);
  // Edge rows: inside (exact edges) and just outside.
  std::int64_t id = 100000;
  const std::vector<pad::PoseSample> inside = {
      row(id++, 85.0, 0.0, 1.5),  row(id++, 95.0, 0.0, 1.5),  row(id++, 90.0, 5.0, 1.5),
      row(id++, 90.0, -5.0, 1.5), row(id++, 90.0, 0.0, 1.45), row(id++, 90.0, 0.0, 1.55)};
  const std::vector<pad::PoseSample> outside = {
      row(id++, 84.99, 0.0, 1.5), row(id++, 95.01, 0.0, 1.5), row(id++, 90.0, 5.01, 1.5),
      row(id++, 90.0, -5.01, 1.5), row(id++, 90.0, 0.0, 1.449), row(id++, 90.0, 0.0, 1.551),
      row(id++, 90.0, 180.0, 1.5)};
  for (const auto& r : inside) EXPECT_TRUE(pad::isRestrictedPose(r.prior())) << r.id;
  for (const auto& r : outside) EXPECT_FALSE(pad::isRestrictedPose(r.prior())) << r.id;
  EXPECT_FALSE(pad::isRestrictedPose(
      pad::CameraPose{std::numeric_limits<double>::quiet_NaN(), 0.0, 1.5}));
  pool.insert(pool.end(), inside.begin(), inside.end());
  pool.insert(pool.end(), outside.begin(), outside.end());

  std::size_t matched = 0;
  for (const auto& r : pool) matched += pad::isRestrictedPose(r.prior()) ? 1 : 0;
  ASSERT_GT(matched, 20u);
  const auto s = pad::sampleSubset(pool, pad::SubsetKind::kRestricted, 20, 3);
  ASSERT_EQ(s.size(), 20u);
  for (const auto& r : s) {
    EXPECT_GE(r.pitch / kDeg, 85.0 - 1e-9);
    EXPECT_LE(r.pitch / kDeg, 95.0 + 1e-9);
    EXPECT_LE(std::abs(r.roll / kDeg), 5.0 + 1e-9);
    EXPECT_GE(r.position.z(), 1.45 - 1e-9);
    EXPECT_LE(r.position.z(), 1.55 + 1e-9);
  }
  // Asking for all of them returns exactly the matched set, edge rows included.
  const auto all = ids(pad::sampleSubset(pool, pad::SubsetKind::kRestricted,
                                         static_cast<int>(matched), 3));
  for (const auto& r : inside) {
    EXPECT_NE(std::find(all.begin(), all.end(), r.id), all.end()) << r.id;
  }
  for (const auto& r : outside) EXPECT_EQ(std::find(all.begin(), all.end(), r.id), all.end());

  const std::string msg = errorOf([&] {
    pad::sampleSubset(pool, pad::SubsetKind::kRestricted, static_cast<int>(matched) + 1, 3);
  });
  EXPECT_NE(msg.find("only " + std::to_string(matched) + " of"), std::string::npos) << msg;
  EXPECT_NE(msg.find("larger pool"), std::string::npos) << msg;
  // More than the pool itself: the same explanation.
  EXPECT_NE(errorOf([&] {
              pad::sampleSubset(pool, pad::SubsetKind::kRestricted,
                                static_cast<int>(pool.size()) + 5, 3);
            }).find("only "),
            std::string::npos);
}

TEST(SubsetSampler, Errors) {
  const auto pool = gridPool(1);
  for (auto kind : {pad::SubsetKind::kNatural, pad::SubsetKind::kUniform, pad::SubsetKind::kRestricted}) {
    const std::string empty = errorOf([&] { pad::sampleSubset({}, kind, 5, 1); });
    EXPECT_NE(empty.find("empty"), std::string::npos) << empty;
    const std::string zero = errorOf([&] { pad::sampleSubset(pool, kind, 0, 1); });
    EXPECT_NE(zero.find("at least 1"), std::string::npos) << zero;
    EXPECT_THROW(pad::sampleSubset(pool, kind, -3, 1), pad::InputError);
  }
  for (auto kind : {pad::SubsetKind::kNatural, pad::SubsetKind::kUniform}) {
    const std::string big = errorOf([&] { pad::sampleSubset(pool, kind, 121, 1); });
    EXPECT_NE(big.find("121 rows requested"), std::string::npos) << big;
    EXPECT_NE(big.find("only 120"), std::string::npos) << big;
    EXPECT_EQ(pad::sampleSubset(pool, kind, 120, 1).size(), 120u);
  }
  // A non-finite pose is named by row for the kinds that bin poses; Natural does not look at them.
  auto bad = pool;
  bad[7].position.z() = std::numeric_limits<double>::quiet_NaN();
  const std::string nan_msg = errorOf([&] { pad::sampleSubset(bad, pad::SubsetKind::kUniform, 5, 1); });
  EXPECT_NE(nan_msg.find("row 7"), std::string::npos) << nan_msg;
  EXPECT_NE(nan_msg.find("height"), std::string::npos) << nan_msg;
  EXPECT_THROW(pad::sampleSubset(bad, pad::SubsetKind::kRestricted, 1, 1), pad::InputError);
  EXPECT_THROW(pad::poseHistogram(bad, pad::PoseAxis::kPitch), pad::InputError);
  EXPECT_EQ(pad::sampleSubset(bad, pad::SubsetKind::kNatural, 5, 1).size(), 5u);
}

TEST(SubsetSampler, HistogramCountsAndRendering) {
  std::vector<pad::PoseSample> rows;
  for (int i = 0; i < 40; ++i) rows.push_back(row(i, 91.0, -1.0, 1.5));  // bin 9
  for (int i = 0; i < 10; ++i) rows.push_back(row(100 + i, 72.0, 6.0, 1.0));  // bin 7
  rows.push_back(row(200, 90.0, 0.0, 1.0));  // exactly 90 deg opens bin 9
  const pad::PoseHistogram h = pad::poseHistogram(rows, pad::PoseAxis::kPitch);
  EXPECT_EQ(h.axis, pad::PoseAxis::kPitch);
  EXPECT_EQ(h.total, 51);
  ASSERT_EQ(h.bins.size(), 3u);  // 7, 8 (empty gap), 9
  EXPECT_EQ(h.bins[0].bin, 7);
  EXPECT_EQ(h.bins[0].count, 10);
  EXPECT_EQ(h.bins[1].bin, 8);
  EXPECT_EQ(h.bins[1].count, 0);
  EXPECT_EQ(h.bins[2].bin, 9);
  EXPECT_EQ(h.bins[2].count, 41);
  EXPECT_EQ(h.bins[2].label, "[90, 100) deg");

  // Bars: 41 -> 20 (the longest), 10 -> round(200 / 41) = 5, 0 -> none.
  const std::string text = pad::renderPoseHistogram(h, 20);
  EXPECT_EQ(text,
            "[70, 80) deg   10  #####\n"
            "[80, 90) deg    0  \n"
            "[90, 100) deg  41  ####################\n");
  // A tiny count still shows one '#'.
  std::vector<pad::PoseSample> skewed = rows;
  for (int i = 0; i < 2000; ++i) skewed.push_back(row(1000 + i, 95.0, 0.0, 1.5));
  const std::string t2 = pad::renderPoseHistogram(pad::poseHistogram(skewed, pad::PoseAxis::kPitch), 10);
  EXPECT_NE(t2.find("   10  #\n"), std::string::npos) << t2;

  const auto roll = pad::poseHistogram(rows, pad::PoseAxis::kRoll);
  ASSERT_EQ(roll.bins.size(), 3u);  // -1, 0, 1
  EXPECT_EQ(roll.bins[0].label, "[-5, 0) deg");
  EXPECT_EQ(roll.bins[0].count, 40);
  EXPECT_EQ(roll.bins[1].count, 1);
  EXPECT_EQ(roll.bins[2].count, 10);
  const auto height = pad::poseHistogram(rows, pad::PoseAxis::kHeight);
  EXPECT_EQ(height.bins.front().label, "[1.0, 1.1) m");
  EXPECT_EQ(height.bins.front().count, 11);
  EXPECT_EQ(height.bins.back().count, 40);
  EXPECT_EQ(height.bins.size(), 6u);  // 10..15

  EXPECT_TRUE(pad::poseHistogram({}, pad::PoseAxis::kRoll).bins.empty());
  EXPECT_EQ(pad::renderPoseHistogram(pad::poseHistogram({}, pad::PoseAxis::kRoll)), "");
  EXPECT_THROW(pad::renderPoseHistogram(h, 0), pad::InputError);
}

TEST(SubsetSampler, SceneSplitSizesAndDisjointness) {
  // Expected sizes from the documented rounding (train / validation / test).
  const std::map<int, std::array<std::size_t, 3>> expected = {
      {1, {1, 0, 0}},  {2, {1, 0, 1}},   {3, {1, 1, 1}},   {7, {5, 1, 1}},
      {10, {7, 1, 2}}, {20, {15, 2, 3}}, {40, {31, 3, 6}}, {100, {76, 9, 15}}};
  for (const auto& [n, sizes] : expected) {
    std::vector<int> scenes;
    for (int i = 0; i < n; ++i) scenes.push_back(1000 - 3 * i);  // any ids, any order
    const pad::SceneSplit s = pad::splitScenes(scenes, 77);
    EXPECT_EQ(s.train.size(), sizes[0]) << n;
    EXPECT_EQ(s.validation.size(), sizes[1]) << n;
    EXPECT_EQ(s.test.size(), sizes[2]) << n;
    std::set<int> all;
    for (const auto* part : {&s.train, &s.validation, &s.test}) {
      EXPECT_TRUE(std::is_sorted(part->begin(), part->end()));
      all.insert(part->begin(), part->end());
    }
    EXPECT_EQ(all.size(), static_cast<std::size_t>(n)) << "overlap or loss at n = " << n;
    EXPECT_EQ(all, std::set<int>(scenes.begin(), scenes.end()));
  }
}

TEST(SubsetSampler, SceneSplitDeterminismAndInputIndependence) {
  std::vector<int> scenes;
  for (int i = 0; i < 60; ++i) scenes.push_back(i);
  const auto a = pad::splitScenes(scenes, 1);
  const auto b = pad::splitScenes(scenes, 1);
  EXPECT_EQ(a.test, b.test);
  EXPECT_EQ(a.validation, b.validation);
  EXPECT_EQ(a.train, b.train);
  EXPECT_NE(pad::splitScenes(scenes, 2).test, a.test);
  // Order and duplicates in the input do not matter.
  std::vector<int> shuffled(scenes.rbegin(), scenes.rend());
  shuffled.insert(shuffled.end(), scenes.begin(), scenes.begin() + 10);
  const auto c = pad::splitScenes(shuffled, 1);
  EXPECT_EQ(c.test, a.test);
  EXPECT_EQ(c.validation, a.validation);
  EXPECT_EQ(c.train, a.train);
  // Over many seeds every scene lands in the test split sometimes (the shuffle is not stuck).
  std::set<int> ever_test;
  for (std::uint64_t seed = 0; seed < 100; ++seed) {
    const auto s = pad::splitScenes(scenes, seed);
    ever_test.insert(s.test.begin(), s.test.end());
  }
  EXPECT_EQ(ever_test.size(), 60u);

  const std::string msg = errorOf([] { pad::splitScenes({}, 1); });
  EXPECT_NE(msg.find("empty"), std::string::npos) << msg;
}

TEST(SubsetSampler, SceneHelpers) {
  const auto pool = biasedPool(400, 9);  // scenes 0..39
  const auto scenes = pad::sceneIdsOf(pool);
  ASSERT_EQ(scenes.size(), 40u);
  EXPECT_EQ(scenes.front(), 0);
  EXPECT_EQ(scenes.back(), 39);
  const auto split = pad::splitScenes(scenes, 3);
  const auto test_rows = pad::rowsInScenes(pool, split.test);
  const auto train_rows = pad::rowsInScenes(pool, split.train);
  const auto val_rows = pad::rowsInScenes(pool, split.validation);
  EXPECT_EQ(test_rows.size() + train_rows.size() + val_rows.size(), pool.size());
  const std::set<int> test_set(split.test.begin(), split.test.end());
  for (const auto& r : train_rows) EXPECT_EQ(test_set.count(r.scene_id), 0u);
  for (const auto& r : test_rows) EXPECT_EQ(test_set.count(r.scene_id), 1u);
  EXPECT_TRUE(std::is_sorted(test_rows.begin(), test_rows.end(),
                             [](const auto& x, const auto& y) { return x.id < y.id; }));
  EXPECT_TRUE(pad::rowsInScenes(pool, {}).empty());
}
