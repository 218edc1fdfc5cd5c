#include "pose_aware_depth/inference/model_contract.h"

#include <cmath>
#include <sstream>

#include "pose_aware_depth/core/error.h"
#include "pose_aware_depth/core/input_limits.h"
#include "pose_aware_depth/core/printable.h"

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

  if (c.kind == ModelKind::kDepth) {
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
    }
    if (!(c.depth_min_m > 0 && c.depth_max_m > c.depth_min_m && c.depth_max_m <= kMaxLengthM)) {
      fail(source, "depth range must satisfy 0 < min_m < max_m <= " + std::to_string(static_cast<int>(kMaxLengthM)) +
                       " m");
    }
  } else if (c.input_channels != 3) {
    fail(source, "pose model must take 3 (RGB) channels, says " + std::to_string(c.input_channels));
  }
  return c;
}

void ModelContract::denormalise(const float* normalised, std::size_t count, float* metres) const {
  const float range = static_cast<float>(depth_max_m - depth_min_m);
  const float lo = static_cast<float>(depth_min_m);
  for (std::size_t i = 0; i < count; ++i) metres[i] = (normalised[i] * 0.5f + 0.5f) * range + lo;
}

ModelInputSpec ModelContract::inputSpec() const {
  ModelInputSpec s;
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
  if (kind == ModelKind::kDepth) {
    d["input"]["layout"] = channelLayout(pose_encoding);
    d["pose_encoding"] = poseEncodingName(pose_encoding);
    d["ceiling_m"] = ceiling_m;
    d["clip_tau_m"] = clip_tau_m;
    d["depth"]["min_m"] = depth_min_m;
    d["depth"]["max_m"] = depth_max_m;
  } else {
    d["input"]["layout"] = {"r", "g", "b"};
  }
  return d.dump(1);
}

}  // namespace pose_aware_depth
