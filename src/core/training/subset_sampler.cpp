#include "pose_aware_depth/core/training/subset_sampler.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <map>
#include <numeric>
#include <set>
#include <sstream>
#include <stdexcept>

#include "pose_aware_depth/core/base/error.h"

namespace pose_aware_depth {
namespace {

constexpr double kRadToDeg = 180.0 / M_PI;
// Slack on the Restricted edges, in deg or m (see the header).
constexpr double kEdgeSlack = 1e-9;

// A histogram lists empty bins between occupied ones only while the span stays printable.
constexpr std::int64_t kMaxHistogramSpan = 1000;

using Index = std::size_t;

// Draws `k` distinct entries of `items` (k <= items.size()) by a partial Fisher-Yates shuffle of a
// copy; the chosen entries are items'[0, k).
template <typename T>
std::vector<T> drawWithoutReplacement(std::vector<T> items, std::size_t k, std::mt19937_64& rng) {
  if (k > items.size()) throw std::logic_error("subset sampler: drawing more items than exist");
  for (std::size_t i = 0; i < k; ++i) {
    const std::size_t j = i + static_cast<std::size_t>(drawIndexBelow(rng, items.size() - i));
    std::swap(items[i], items[j]);
  }
  items.resize(k);
  return items;
}

std::vector<PoseSample> rowsAt(const std::vector<PoseSample>& pool, std::vector<Index> indices) {
  std::sort(indices.begin(), indices.end());
  std::vector<PoseSample> out;
  out.reserve(indices.size());
  for (Index i : indices) out.push_back(pool[i]);
  return out;
}

void checkRowPose(const PoseSample& row, Index index, const char* context) {
  const CameraPose p = row.prior();
  const char* bad = !std::isfinite(p.pitch)    ? "pitch"
                    : !std::isfinite(p.roll)   ? "roll"
                    : !std::isfinite(p.height) ? "height"
                                               : nullptr;
  if (bad != nullptr) {
    std::ostringstream s;
    s << context << ": pose pool row " << index << " (id " << row.id << ", scene " << row.scene_id
      << ") has a non-finite " << bad << "; regenerate or clean the pose pool";
    throw InputError(s.str());
  }
}

// Water-filling split of `quota` over children with the given capacities (all > 0,
// quota <= sum of capacities); see the header.
std::vector<std::int64_t> splitEvenly(std::int64_t quota, const std::vector<std::int64_t>& capacity,
                                      std::mt19937_64& rng) {
  auto filled = [&](std::int64_t level) {
    std::int64_t s = 0;
    for (std::int64_t c : capacity) s += std::min(c, level);
    return s;
  };
  // Largest level L in [0, max capacity] with filled(L) <= quota (filled is non-decreasing).
  std::int64_t lo = 0, hi = *std::max_element(capacity.begin(), capacity.end());
  while (lo < hi) {
    const std::int64_t mid = lo + (hi - lo + 1) / 2;
    if (filled(mid) <= quota) {
      lo = mid;
    } else {
      hi = mid - 1;
    }
  }
  const std::int64_t level = lo;
  std::vector<std::int64_t> share(capacity.size());
  std::vector<Index> open;  // children that can take one more row
  for (Index i = 0; i < capacity.size(); ++i) {
    share[i] = std::min(capacity[i], level);
    if (capacity[i] > level) open.push_back(i);
  }
  const std::int64_t remainder = quota - filled(level);
  // remainder < open.size(), otherwise level + 1 would have fitted.
  for (Index i : drawWithoutReplacement(open, static_cast<std::size_t>(remainder), rng)) {
    ++share[i];
  }
  return share;
}

using HeightBins = std::map<int, std::vector<Index>>;
using RollBins = std::map<int, HeightBins>;
using PitchBins = std::map<int, RollBins>;

std::int64_t rowsUnder(const HeightBins& h) {
  std::int64_t n = 0;
  for (const auto& kv : h) n += static_cast<std::int64_t>(kv.second.size());
  return n;
}
std::int64_t rowsUnder(const RollBins& r) {
  std::int64_t n = 0;
  for (const auto& kv : r) n += rowsUnder(kv.second);
  return n;
}
std::int64_t rowsUnder(const std::vector<Index>& leaf) {
  return static_cast<std::int64_t>(leaf.size());
}

// Splits `quota` over the children of one tree node and hands each child its share.
template <typename Map, typename Visit>
void splitOver(const Map& children, std::int64_t quota, std::mt19937_64& rng, Visit visit) {
  std::vector<std::int64_t> capacity;
  capacity.reserve(children.size());
  for (const auto& kv : children) capacity.push_back(rowsUnder(kv.second));
  const std::vector<std::int64_t> share = splitEvenly(quota, capacity, rng);
  Index i = 0;
  for (const auto& kv : children) visit(kv.second, share[i++]);
}

std::vector<Index> sampleUniform(const std::vector<PoseSample>& pool, int count,
                                 std::mt19937_64& rng) {
  PitchBins tree;
  for (Index i = 0; i < pool.size(); ++i) {
    checkRowPose(pool[i], i, "uniform subset");
    const CameraPose p = pool[i].prior();
    tree[poseBin(PoseAxis::kPitch, p.pitch)][poseBin(PoseAxis::kRoll, p.roll)]
        [poseBin(PoseAxis::kHeight, p.height)]
            .push_back(i);
  }
  std::vector<Index> chosen;
  chosen.reserve(static_cast<std::size_t>(count));
  splitOver(tree, count, rng, [&](const RollBins& rolls, std::int64_t pitch_share) {
    splitOver(rolls, pitch_share, rng, [&](const HeightBins& heights, std::int64_t roll_share) {
      splitOver(heights, roll_share, rng, [&](const std::vector<Index>& leaf, std::int64_t n) {
        for (Index i : drawWithoutReplacement(leaf, static_cast<std::size_t>(n), rng)) {
          chosen.push_back(i);
        }
      });
    });
  });
  return chosen;
}

std::vector<Index> allIndices(std::size_t n) {
  std::vector<Index> v(n);
  std::iota(v.begin(), v.end(), Index{0});
  return v;
}

}  // namespace

SubsetKind parseSubsetKind(const std::string& name) {
  if (name == "natural") return SubsetKind::kNatural;
  if (name == "uniform") return SubsetKind::kUniform;
  if (name == "restricted") return SubsetKind::kRestricted;
  throw InputError("subset kind '" + name + "' is not one of natural, uniform, restricted");
}

const char* subsetKindName(SubsetKind kind) {
  switch (kind) {
    case SubsetKind::kNatural: return "natural";
    case SubsetKind::kUniform: return "uniform";
    case SubsetKind::kRestricted: return "restricted";
  }
  return "?";
}

bool isRestrictedPose(const CameraPose& pose) {
  const double pitch_deg = pose.pitch * kRadToDeg;
  const double roll_deg = pose.roll * kRadToDeg;
  // Written so that NaN fails every comparison.
  return pitch_deg >= kRestrictedPitchMinDeg - kEdgeSlack &&
         pitch_deg <= kRestrictedPitchMaxDeg + kEdgeSlack &&
         std::abs(roll_deg) <= kRestrictedMaxAbsRollDeg + kEdgeSlack &&
         pose.height >= kRestrictedHeightMinM - kEdgeSlack &&
         pose.height <= kRestrictedHeightMaxM + kEdgeSlack;
}

std::uint64_t drawIndexBelow(std::mt19937_64& rng, std::uint64_t n) {
  if (n == 0) throw InputError("drawIndexBelow: the range [0, n) is empty (n = 0)");
  static_assert(std::mt19937_64::min() == 0 && std::mt19937_64::max() == ~std::uint64_t{0},
                "mt19937_64 must produce full 64-bit words");
  // 2^64 mod n, computed in 64-bit unsigned arithmetic: (2^64 - n) mod n.
  const std::uint64_t reject_below = (std::uint64_t{0} - n) % n;
  for (;;) {
    const std::uint64_t x = rng();
    if (x >= reject_below) return x % n;
  }
}

std::vector<PoseSample> sampleSubset(const std::vector<PoseSample>& pool, SubsetKind kind,
                                     int count, std::uint64_t seed) {
  const std::string what = std::string(subsetKindName(kind)) + " subset";
  if (pool.empty()) {
    throw InputError(what + ": the pose pool is empty; generate a pool with at least " +
                     std::to_string(std::max(count, 1)) + " rows first");
  }
  if (count <= 0) {
    throw InputError(what + ": the requested size is " + std::to_string(count) +
                     "; ask for at least 1 row");
  }
  if (kind != SubsetKind::kRestricted && static_cast<std::size_t>(count) > pool.size()) {
    throw InputError(what + ": " + std::to_string(count) + " rows requested but the pose pool has " +
                     "only " + std::to_string(pool.size()) +
                     "; ask for at most that many or generate a larger pool");
  }
  std::mt19937_64 rng(seed);
  switch (kind) {
    case SubsetKind::kNatural:
      return rowsAt(pool, drawWithoutReplacement(allIndices(pool.size()),
                                                 static_cast<std::size_t>(count), rng));
    case SubsetKind::kUniform:
      return rowsAt(pool, sampleUniform(pool, count, rng));
    case SubsetKind::kRestricted: {
      std::vector<Index> matched;
      for (Index i = 0; i < pool.size(); ++i) {
        checkRowPose(pool[i], i, what.c_str());
        if (isRestrictedPose(pool[i].prior())) matched.push_back(i);
      }
      if (matched.size() < static_cast<std::size_t>(count)) {
        std::ostringstream s;
        s << what << ": only " << matched.size() << " of the pose pool's " << pool.size()
          << " rows have pitch in [85, 95] deg, height in [1.45, 1.55] m and |roll| <= 5 deg, but "
          << count << " were requested; generate a larger pool (or one whose poses concentrate "
          << "near an upright camera at 1.5 m) or ask for at most " << matched.size();
        throw InputError(s.str());
      }
      return rowsAt(pool,
                    drawWithoutReplacement(matched, static_cast<std::size_t>(count), rng));
    }
  }
  throw InputError(what + ": unknown subset kind");
}

PoseHistogram poseHistogram(const std::vector<PoseSample>& rows, PoseAxis axis) {
  PoseHistogram h;
  h.axis = axis;
  std::map<int, std::int64_t> counts;
  for (Index i = 0; i < rows.size(); ++i) {
    checkRowPose(rows[i], i, "pose histogram");
    const CameraPose p = rows[i].prior();
    const double value =
        axis == PoseAxis::kPitch ? p.pitch : axis == PoseAxis::kRoll ? p.roll : p.height;
    ++counts[poseBin(axis, value)];
  }
  h.total = static_cast<std::int64_t>(rows.size());
  if (counts.empty()) return h;
  const std::int64_t first = counts.begin()->first, last = counts.rbegin()->first;
  const bool fill_gaps = last - first < kMaxHistogramSpan;
  for (std::int64_t b = first; b <= last; ++b) {
    const auto it = counts.find(static_cast<int>(b));
    if (it == counts.end() && !fill_gaps) continue;
    PoseHistogramBin bin;
    bin.bin = static_cast<int>(b);
    bin.label = poseBinLabel(axis, bin.bin);
    bin.count = it == counts.end() ? 0 : it->second;
    h.bins.push_back(std::move(bin));
  }
  return h;
}

std::string renderPoseHistogram(const PoseHistogram& histogram, int bar_width) {
  if (bar_width < 1) {
    throw InputError("pose histogram: bar width " + std::to_string(bar_width) +
                     " is too small; use at least 1 character");
  }
  std::size_t label_width = 0, count_width = 1;
  std::int64_t max_count = 0;
  for (const PoseHistogramBin& b : histogram.bins) {
    label_width = std::max(label_width, b.label.size());
    count_width = std::max(count_width, std::to_string(b.count).size());
    max_count = std::max(max_count, b.count);
  }
  std::ostringstream s;
  for (const PoseHistogramBin& b : histogram.bins) {
    std::int64_t bar = 0;
    if (b.count > 0) {
      // Round to nearest, but never hide a non-empty bin.
      bar = std::max<std::int64_t>(1, (b.count * bar_width + max_count / 2) / max_count);
    }
    s << std::left << std::setw(static_cast<int>(label_width)) << b.label << "  " << std::right
      << std::setw(static_cast<int>(count_width)) << b.count << "  "
      << std::string(static_cast<std::size_t>(bar), '#') << "\n";
  }
  return s.str();
}

SceneSplit splitScenes(const std::vector<int>& scene_ids, std::uint64_t seed) {
  if (scene_ids.empty()) {
    throw InputError("scene split: the list of scene ids is empty; generate at least one scene "
                     "(two or more for a non-empty test split)");
  }
  const std::set<int> distinct(scene_ids.begin(), scene_ids.end());
  const std::int64_t n = static_cast<std::int64_t>(distinct.size());
  std::int64_t n_test = (kTestScenePercent * n + 50) / 100;
  if (n >= 2) n_test = std::max<std::int64_t>(n_test, 1);
  const std::int64_t m = n - n_test;
  std::int64_t n_val = (kValidationScenePercent * m + 50) / 100;
  if (m >= 2) n_val = std::max<std::int64_t>(n_val, 1);

  std::mt19937_64 rng(seed);
  const std::vector<int> order = drawWithoutReplacement(
      std::vector<int>(distinct.begin(), distinct.end()), static_cast<std::size_t>(n), rng);
  SceneSplit split;
  split.test.assign(order.begin(), order.begin() + n_test);
  split.validation.assign(order.begin() + n_test, order.begin() + n_test + n_val);
  split.train.assign(order.begin() + n_test + n_val, order.end());
  std::sort(split.test.begin(), split.test.end());
  std::sort(split.validation.begin(), split.validation.end());
  std::sort(split.train.begin(), split.train.end());
  return split;
}

std::vector<int> sceneIdsOf(const std::vector<PoseSample>& pool) {
  std::set<int> distinct;
  for (const PoseSample& row : pool) distinct.insert(row.scene_id);
  return std::vector<int>(distinct.begin(), distinct.end());
}

std::vector<PoseSample> rowsInScenes(const std::vector<PoseSample>& pool,
                                     const std::vector<int>& scenes) {
  const std::set<int> wanted(scenes.begin(), scenes.end());
  std::vector<PoseSample> out;
  for (const PoseSample& row : pool) {
    if (wanted.count(row.scene_id) != 0) out.push_back(row);
  }
  return out;
}

}  // namespace pose_aware_depth
