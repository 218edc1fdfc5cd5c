#include "pose_aware_depth/inference/model_contract.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/base/input_limits.h"
#include "pose_aware_depth/core/base/printable.h"

namespace pose_aware_depth {

namespace {
[[noreturn]] void fail(const std::string& source, const std::string& problem) {
  throw InputError(source + ": model contract " + problem);
}

template <typename T>
T getField(const nlohmann::json& j, const char* key, const std::string& where, const std::string& source) {
  if (!j.contains(key)) fail(source, "has no '" + where + key + "'");
  try {
    return j.at(key).get<T>();
  } catch (const nlohmann::json::exception&) {
    fail(source, "field '" + where + key + "' has the wrong type");
  }
}

// An integer field within [lo, hi]. nlohmann's get<int>() of 1e300 or 2^40 would convert out of
// range (undefined for a double), so the type and the range are checked on the JSON value first.
int getIntField(const nlohmann::json& j, const char* key, const std::string& where, const std::string& source,
                long long lo, long long hi) {
  if (!j.contains(key)) fail(source, "has no '" + where + key + "'");
  const nlohmann::json& v = j.at(key);
  if (!v.is_number_integer()) fail(source, "field '" + where + key + "' must be an integer");
  const bool in_range = v.is_number_unsigned() ? v.get<unsigned long long>() <= static_cast<unsigned long long>(hi)
                                               : (v.get<long long>() >= lo && v.get<long long>() <= hi);
  if (!in_range || v.get<long long>() < lo) {
    fail(source, "field '" + where + key + "' = " + printable(v.dump()) + " is outside [" + std::to_string(lo) +
                     ", " + std::to_string(hi) + "]");
  }
  return static_cast<int>(v.get<long long>());
}
}  // namespace

ModelContract ModelContract::fromJson(const std::string& text, const std::string& source) {
  ModelContract c;
  try {
    c.document = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    fail(source, std::string("is not valid JSON (") + e.what() + ")");
  }
  const nlohmann::json& d = c.document;
  if (!d.is_object()) fail(source, "is not a JSON object");
  const std::string format = getField<std::string>(d, "format", "", source);
  if (format != kFormat) {
    fail(source, "format '" + printable(format) + "' is not '" + kFormat + "' (made by another tool or version?)");
  }
  const std::string kind = getField<std::string>(d, "kind", "", source);
  if (kind == "depth") c.kind = ModelKind::kDepth;
  else if (kind == "pose") c.kind = ModelKind::kPose;
  else fail(source, "kind '" + printable(kind) + "' is neither 'depth' nor 'pose'");

  if (d.contains("architecture") && d["architecture"].is_object() && d["architecture"].contains("name")) {
    c.architecture = getField<std::string>(d["architecture"], "name", "architecture.", source);
  }
  if (!d.contains("input") || !d["input"].is_object()) fail(source, "has no 'input' object");
  const nlohmann::json& in = d["input"];
  c.input_width = getIntField(in, "width", "input.", source, 1, kMaxInputSide);
  c.input_height = getIntField(in, "height", "input.", source, 1, kMaxInputSide);
  c.input_channels = getIntField(in, "channels", "input.", source, 1, kMaxInputChannels);
  const std::string size_problem = imageSizeProblem(c.input_width, c.input_height, kMaxInputSide, kMaxInputPixels);
  if (!size_problem.empty()) fail(source, "input size " + size_problem + " (is the contract damaged?)");
  std::vector<std::string> layout;
  if (in.contains("layout")) layout = getField<std::vector<std::string>>(in, "layout", "input.", source);
  if (!layout.empty() && static_cast<int>(layout.size()) != c.input_channels) {
    fail(source, "input.layout has " + std::to_string(layout.size()) + " names for " +
                     std::to_string(c.input_channels) + " channels");
  }

  if (in.contains("mean") || in.contains("std")) {
    if (!in.contains("mean") || !in.contains("std")) fail(source, "needs both input.mean and input.std (or neither)");
    const std::vector<double> mean = getField<std::vector<double>>(in, "mean", "input.", source);
    const std::vector<double> sd = getField<std::vector<double>>(in, "std", "input.", source);
    if (mean.size() != 3 || sd.size() != 3) {
      fail(source, "input.mean and input.std need 3 values each (r, g, b), got " + std::to_string(mean.size()) +
                       " and " + std::to_string(sd.size()));
    }
    for (int i = 0; i < 3; ++i) {
      if (!(std::abs(mean[i]) <= kMaxAbsMean) || !(sd[i] >= kMinStd && sd[i] <= kMaxStd)) {
        std::ostringstream m;
        m << "input.mean must lie in [-" << kMaxAbsMean << ", " << kMaxAbsMean << "] and input.std in [" << kMinStd
          << ", " << kMaxStd << "] (of x / 255, e.g. ImageNet 0.485 and 0.229), got mean " << mean[i] << " and std "
          << sd[i] << " for channel " << i;
        fail(source, m.str());
      }
      c.mean[i] = mean[i];
      c.stddev[i] = sd[i];
    }
    c.mean_std = true;
  }
  if (in.contains("size_multiple") && !in["size_multiple"].is_null()) {
    c.size_multiple = getField<int>(in, "size_multiple", "input.", source);
    if (c.size_multiple < 1) fail(source, "input.size_multiple must be a positive integer (14, 32, ...)");
    if (c.input_width % c.size_multiple != 0 || c.input_height % c.size_multiple != 0) {
      fail(source, "input size " + std::to_string(c.input_width) + "x" + std::to_string(c.input_height) +
                       " does not divide by input.size_multiple " + std::to_string(c.size_multiple) +
                       "; give a size whose sides are multiples of it");
    }
  }

  if (c.kind == ModelKind::kDepth) {
    if (d.contains("output") && d["output"].is_object() && d["output"].contains("kind")) {
      const std::string ok = getField<std::string>(d["output"], "kind", "output.", source);
      try {
        c.output_kind = parseDepthOutputKind(ok);
      } catch (const InputError& e) {
        fail(source, std::string("field 'output.kind': ") + e.what());
      }
    }
    c.pose_encoding = parsePoseEncoding(getField<std::string>(d, "pose_encoding", "", source));
    if (channelsForEncoding(c.pose_encoding) != c.input_channels) {
      fail(source, "says " + std::to_string(c.input_channels) + " input channels but pose encoding '" +
                       poseEncodingName(c.pose_encoding) + "' needs " +
                       std::to_string(channelsForEncoding(c.pose_encoding)));
    }
    if (!layout.empty() && layout != channelLayout(c.pose_encoding)) {
      fail(source, "input.layout does not match pose encoding '" +
                       std::string(poseEncodingName(c.pose_encoding)) + "'");
    }
    if (d.contains("ceiling_m")) c.ceiling_m = getField<double>(d, "ceiling_m", "", source);
    if (d.contains("clip_tau_m")) c.clip_tau_m = getField<double>(d, "clip_tau_m", "", source);
    if (!(c.ceiling_m > 0 && c.ceiling_m <= kMaxLengthM)) {
      fail(source, "ceiling_m must be in (0, " + std::to_string(static_cast<int>(kMaxLengthM)) + "] m");
    }
    if (!(c.clip_tau_m > 0 && c.clip_tau_m <= kMaxLengthM)) {
      fail(source, "clip_tau_m must be in (0, " + std::to_string(static_cast<int>(kMaxLengthM)) + "] m");
    }
    if (d.contains("depth") && d["depth"].is_object()) {
      c.depth_min_m = getField<double>(d["depth"], "min_m", "depth.", source);
      c.depth_max_m = getField<double>(d["depth"], "max_m", "depth.", source);
      if (d["depth"].contains("normalisation")) {
        const std::string n = getField<std::string>(d["depth"], "normalisation", "depth.", source);
        try {
          c.depth_normalisation = parseDepthNormalisation(n);
        } catch (const InputError& e) {
          fail(source, std::string("depth.normalisation: ") + e.what());
        }
      }
    }
    if (!(c.depth_min_m > 0 && c.depth_max_m > c.depth_min_m && c.depth_max_m <= kMaxLengthM)) {
      fail(source, "depth range must satisfy 0 < min_m < max_m <= " + std::to_string(static_cast<int>(kMaxLengthM)) +
                       " m");
    }
    if (c.isRelative() && c.pose_encoding != PoseEncoding::kNone) {
      fail(source, std::string("output.kind '") + depthOutputKindName(c.output_kind) +
                       "' needs an RGB-only model (pose encoding 'none'), not '" +
                       poseEncodingName(c.pose_encoding) + "'");
    }
  } else if (c.input_channels != 3) {
    fail(source, "pose model must take 3 (RGB) channels, says " + std::to_string(c.input_channels));
  }
  return c;
}

void ModelContract::denormalise(const float* normalised, std::size_t count, float* metres) const {
  if (depth_normalisation == DepthNormalisation::kLog) {
    const DepthRange r = depthRange();
    for (std::size_t i = 0; i < count; ++i) metres[i] = static_cast<float>(r.denormalise(normalised[i]));
    return;
  }
  const float range = static_cast<float>(depth_max_m - depth_min_m);
  const float lo = static_cast<float>(depth_min_m);
  for (std::size_t i = 0; i < count; ++i) metres[i] = (normalised[i] * 0.5f + 0.5f) * range + lo;
}

void ModelContract::rawOutput(const float* network, std::size_t count, float* out) const {
  if (output_kind == DepthOutputKind::kMetricDepth) {
    denormalise(network, count, out);
  } else if (out != network) {
    std::copy(network, network + count, out);
  }
}

ModelInputSpec ModelContract::inputSpec() const {
  ModelInputSpec s;
  if (mean_std) s.setMeanStd(mean, stddev);
  s.size_multiple = size_multiple;
  s.width = input_width;
  s.height = input_height;
  s.encoding = pose_encoding;
  s.ceiling_m = ceiling_m;
  s.clip_tau_m = clip_tau_m;
  return s;
}

std::string ModelContract::toJson() const {
  nlohmann::json d = document.is_object() ? document : nlohmann::json::object();
  d["format"] = kFormat;
  d["kind"] = kind == ModelKind::kDepth ? "depth" : "pose";
  if (!d.contains("architecture") || !d["architecture"].is_object()) d["architecture"] = nlohmann::json::object();
  d["architecture"]["name"] = architecture;
  d["input"]["width"] = input_width;
  d["input"]["height"] = input_height;
  d["input"]["channels"] = input_channels;
  if (mean_std) {
    d["input"]["mean"] = {mean[0], mean[1], mean[2]};
    d["input"]["std"] = {stddev[0], stddev[1], stddev[2]};
    d["input"].erase("rgb_range");
  }
  if (size_multiple > 0) d["input"]["size_multiple"] = size_multiple;
  if (kind == ModelKind::kDepth) {
    d["input"]["layout"] = channelLayout(pose_encoding);
    d["pose_encoding"] = poseEncodingName(pose_encoding);
    d["ceiling_m"] = ceiling_m;
    d["clip_tau_m"] = clip_tau_m;
    d["depth"]["min_m"] = depth_min_m;
    d["depth"]["max_m"] = depth_max_m;
    if (!d.contains("output") || !d["output"].is_object()) d["output"] = nlohmann::json::object();
    d["output"]["kind"] = depthOutputKindName(output_kind);
    d["depth"]["normalisation"] = depthNormalisationContractName(depth_normalisation);
    std::ostringstream formula;
    formula.precision(17);
    if (depth_normalisation == DepthNormalisation::kLog) {
      formula << "y' = ((ln y - ln " << depth_min_m << ") / (ln " << depth_max_m << " - ln " << depth_min_m
              << ") - 0.5) * 2";
    } else {
      formula << "y' = ((y - " << depth_min_m << ") / " << (depth_max_m - depth_min_m) << " - 0.5) * 2";
    }
    d["depth"]["formula"] = formula.str();
  } else {
    d["input"]["layout"] = {"r", "g", "b"};
  }
  return d.dump(1);
}

}  // namespace pose_aware_depth
