#include "pose_aware_depth/core/training/resampling_weights.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>

#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/geometry/pose_bins.h"
#include "pose_aware_depth/core/base/random_draws.h"

namespace pose_aware_depth {

std::vector<double> pitchResamplingWeights(const std::vector<double>& pitch, WeightNormalisation norm) {
  if (pitch.empty()) throw InputError("RS weights: the list of training poses is empty");
  std::vector<int> bins(pitch.size());
  std::map<int, std::size_t> counts;
  for (std::size_t i = 0; i < pitch.size(); ++i) {
    if (!std::isfinite(pitch[i])) {
      std::ostringstream s;
      s << "RS weights: pose " << i << " has a non-finite pitch (" << pitch[i] << ")";
      throw InputError(s.str());
    }
    bins[i] = poseBin(PoseAxis::kPitch, pitch[i]);
    ++counts[bins[i]];
  }
  const double B = static_cast<double>(counts.size());
  const double numerator = norm == WeightNormalisation::kSumOne ? 1.0 : static_cast<double>(pitch.size());
  std::vector<double> w(pitch.size());
  for (std::size_t i = 0; i < pitch.size(); ++i) {
    w[i] = numerator / (B * static_cast<double>(counts[bins[i]]));
  }
  return w;
}

std::vector<double> resamplingWeights(const std::vector<CameraPose>& poses, WeightNormalisation norm) {
  std::vector<double> p(poses.size());
  std::transform(poses.begin(), poses.end(), p.begin(), [](const CameraPose& x) { return x.pitch; });
  return pitchResamplingWeights(p, norm);
}

std::vector<double> resamplingWeights(const std::vector<PoseSample>& pool, WeightNormalisation norm) {
  std::vector<double> p(pool.size());
  std::transform(pool.begin(), pool.end(), p.begin(), [](const PoseSample& x) { return x.pitch; });
  return pitchResamplingWeights(p, norm);
}

WeightedIndexSampler::WeightedIndexSampler(const std::vector<double>& weights) {
  if (weights.empty()) throw InputError("weighted sampler: the weight list is empty");
  weights_ = weights;
  cumulative_.resize(weights.size());
  double sum = 0.0;
  bool any_positive = false;
  for (std::size_t i = 0; i < weights.size(); ++i) {
    if (!std::isfinite(weights[i]) || weights[i] < 0.0) {
      std::ostringstream s;
      s << "weighted sampler: weight " << i << " is " << weights[i] << "; weights must be finite and >= 0";
      throw InputError(s.str());
    }
    sum += weights[i];
    cumulative_[i] = sum;
    if (weights[i] > 0.0) {
      any_positive = true;
      last_positive_ = i;
    }
  }
  if (!any_positive) throw InputError("weighted sampler: all weights are zero; nothing can be drawn");
  if (!std::isfinite(sum)) throw InputError("weighted sampler: the weights' sum overflows");
}

std::size_t WeightedIndexSampler::draw(std::mt19937_64& rng) const {
  const double u = unitDraw(rng) * cumulative_.back();
  const auto it = std::upper_bound(cumulative_.begin(), cumulative_.end(), u);
  const std::size_t i = static_cast<std::size_t>(it - cumulative_.begin());
  // u < total in exact arithmetic; if the product rounded up to the total, take the last drawable index.
  return i < cumulative_.size() ? i : last_positive_;
}

std::vector<std::size_t> WeightedIndexSampler::draw(std::mt19937_64& rng, std::size_t count) const {
  std::vector<std::size_t> out(count);
  for (auto& i : out) i = draw(rng);
  return out;
}

double WeightedIndexSampler::probability(std::size_t i) const {
  if (i >= cumulative_.size()) {
    std::ostringstream s;
    s << "weighted sampler: index " << i << " is out of range (" << cumulative_.size() << " weights)";
    throw InputError(s.str());
  }
  return weights_[i] / cumulative_.back();
}

}  // namespace pose_aware_depth
