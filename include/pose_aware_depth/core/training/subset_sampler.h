#pragma once
// Pose-distribution subsets of a pose pool (CONVENTIONS.md, "Pose-distribution subsets") and the
// scene-wise train / validation / test split.
//
// Randomness: std::mt19937_64 seeded with the caller's 64-bit seed (its output sequence is fixed by
// the C++ standard), and integer draws by drawIndexBelow() below instead of
// std::uniform_int_distribution, whose algorithm the standard leaves to the library. So a (pool,
// kind, count, seed) gives the same rows with any compiler and standard library.
//
// Subsets return copies of the chosen rows in the pool's order (not in draw order), ids unchanged.
//
// Natural: `count` rows drawn uniformly at random without replacement (a partial Fisher-Yates
//   shuffle of the row indices), so the subset keeps the pool's pose distribution and its bias.
//
// Uniform: about equal counts per pitch bin, then per roll bin within it, then per height bin
//   (pose_bins.h; priority pitch -> roll -> height). Rows are grouped into a tree pitch bin -> roll bin
//   -> height bin (non-empty bins only). At each level a quota q is split over the non-empty child
//   bins by water-filling: each child gets min(capacity, L), where capacity is the number of pool
//   rows under it and L the largest level with sum_i min(capacity_i, L) <= q; the r = q - that sum
//   left over (fewer than the number of children with capacity > L) go one each to r of those
//   children chosen at random. So a bin with too few rows gives all it has and the rest is spread
//   evenly over the others, and unsaturated siblings differ by at most 1. The top quota is `count`;
//   each pitch bin's share is split over its roll bins, each roll bin's share over its height bins,
//   and in each height bin its share of rows is drawn uniformly without replacement. The tree is
//   walked in ascending bin order (pitch, then roll, then height), which fixes the use of the RNG.
//
// Restricted: the rows with pitch in [85, 95] deg, height in [1.45, 1.55] m and |roll| <= 5 deg
//   (all inclusive, with a 1e-9 slack in deg / m so that values given exactly on an edge stay
//   inside despite the rad <-> deg round trip), then `count` of those at random as in Natural.
//
// Errors (InputError): empty pool; count <= 0; count > pool size (Natural, Uniform); fewer than
// `count` rows inside the Restricted ranges (the message says how many matched); a non-finite pitch,
// roll or height in a row that Uniform, Restricted or a histogram needs (the message names the row).
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "pose_aware_depth/core/geometry/pose_bins.h"
#include "pose_aware_depth/core/synth/pose_sample.h"

namespace pose_aware_depth {

enum class SubsetKind { kNatural, kUniform, kRestricted };

/// "natural", "uniform", "restricted" (exactly these, lower case); InputError otherwise.
SubsetKind parseSubsetKind(const std::string& name);
const char* subsetKindName(SubsetKind kind);

/// Restricted ranges (inclusive), display units.
constexpr double kRestrictedPitchMinDeg = 85.0;
constexpr double kRestrictedPitchMaxDeg = 95.0;
constexpr double kRestrictedMaxAbsRollDeg = 5.0;
constexpr double kRestrictedHeightMinM = 1.45;
constexpr double kRestrictedHeightMaxM = 1.55;

/// True when a pose (pitch, roll in rad, height in m) lies inside the Restricted ranges; false for
/// non-finite values.
bool isRestrictedPose(const CameraPose& pose);

/// The subset of `pool` of the given kind and size, deterministic per seed (see above).
std::vector<PoseSample> sampleSubset(const std::vector<PoseSample>& pool, SubsetKind kind,
                                     int count, std::uint64_t seed);

/// An unbiased integer in [0, n) from rng, n >= 1 (InputError for n == 0): draws x until
/// x >= 2^64 mod n, then returns x mod n, so every value has the same number of preimages.
std::uint64_t drawIndexBelow(std::mt19937_64& rng, std::uint64_t n);

// ---------------------------------------------------------------------------------------------------
// Histograms (for `padepth subset` and reports)
// ---------------------------------------------------------------------------------------------------
struct PoseHistogramBin {
  int bin = 0;             ///< poseBin(axis, value)
  std::string label;       ///< poseBinLabel(axis, bin)
  std::int64_t count = 0;
};

struct PoseHistogram {
  PoseAxis axis = PoseAxis::kPitch;
  /// Every bin from the lowest to the highest occupied one, ascending, including empty bins in
  /// between (so gaps show) as long as that span is under 1000 bins (otherwise only occupied bins);
  /// empty when there are no rows.
  std::vector<PoseHistogramBin> bins;
  std::int64_t total = 0;  ///< number of rows counted
};

/// Counts of rows per bin along one axis (height = position.z).
PoseHistogram poseHistogram(const std::vector<PoseSample>& rows, PoseAxis axis);

/// One line per bin, "<label>  <count>  <bar>\n", labels left-aligned and counts right-aligned to
/// common widths; the longest bar has bar_width '#' characters, bars scale linearly with the count
/// and a non-zero count shows at least one '#'. Empty string for an empty histogram.
/// InputError for bar_width < 1.
std::string renderPoseHistogram(const PoseHistogram& histogram, int bar_width = 40);

// ---------------------------------------------------------------------------------------------------
// Scene-wise split: train and test from disjoint scenes (85 / 15), validation = 10 % of the
// training scenes, for model selection (never the test set).
// ---------------------------------------------------------------------------------------------------
constexpr int kTestScenePercent = 15;
constexpr int kValidationScenePercent = 10;

struct SceneSplit {
  std::vector<int> train;       ///< ascending; disjoint from validation and test
  std::vector<int> validation;  ///< ascending; taken out of the 85 % training share
  std::vector<int> test;        ///< ascending
};

/// Splits the distinct scene ids (duplicates in the input are ignored, its order does not matter):
/// with n distinct scenes, n_test = round_half_up(15 n / 100) in integer arithmetic, raised to 1
/// when n >= 2; of the m = n - n_test remaining scenes, n_val = round_half_up(10 m / 100), raised to
/// 1 when m >= 2; the other m - n_val scenes are the training set, which therefore always keeps at
/// least one scene. Examples: n = 1 -> 1/0/0 (train/val/test); 2 -> 1/0/1; 3 -> 1/1/1;
/// 10 -> 7/1/2; 20 -> 15/2/3; 100 -> 76/9/15. Which scenes go where is a seeded shuffle of the sorted
/// distinct ids: the first n_test are test, the next n_val validation, the rest train.
/// InputError for an empty list.
SceneSplit splitScenes(const std::vector<int>& scene_ids, std::uint64_t seed);

/// Distinct scene ids of a pool, ascending.
std::vector<int> sceneIdsOf(const std::vector<PoseSample>& pool);

/// The rows of `pool` whose scene is in `scenes`, in pool order.
std::vector<PoseSample> rowsInScenes(const std::vector<PoseSample>& pool,
                                     const std::vector<int>& scenes);

}  // namespace pose_aware_depth
