#pragma once
// How well a score ranks good items above bad ones: the area under the ROC curve, for the tests that
// measure a confidence against the ground truth's errors. Header-only and dependency-free.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <utility>
#include <vector>

namespace pose_aware_depth {
namespace test_ranking {

/// (score, good) pairs: P(score of a good item > score of a bad one), ties counted half; NaN when
/// either class is empty.
inline double auroc(std::vector<std::pair<float, bool>> v) {
  std::sort(v.begin(), v.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  double rank_sum = 0.0, good = 0.0;
  std::size_t i = 0;
  while (i < v.size()) {
    std::size_t j = i;
    while (j < v.size() && v[j].first == v[i].first) ++j;
    const double mid_rank = 0.5 * (i + 1 + j);  // 1-based mean rank of the tie group
    for (std::size_t q = i; q < j; ++q) {
      if (v[q].second) {
        rank_sum += mid_rank;
        good += 1.0;
      }
    }
    i = j;
  }
  const double bad = static_cast<double>(v.size()) - good;
  if (good == 0 || bad == 0) return std::nan("");
  return (rank_sum - good * (good + 1) / 2.0) / (good * bad);
}

}  // namespace test_ranking
}  // namespace pose_aware_depth
