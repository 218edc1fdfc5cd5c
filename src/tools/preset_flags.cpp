#include "preset_flags.h"

#include <cerrno>
#include <cstdio>
#include <cstdlib>

#include "pose_aware_depth/core/base/error.h"

namespace pose_aware_depth {
namespace cli {
namespace {

std::string shortNum(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.4g", v);
  return buf;
}

std::string perPresetDefaults(const PresetParameter& p) {
  std::string s;
  for (const std::string& name : posePresetNames()) {
    PosePreset preset = posePreset(name);
    s += (s.empty() ? "" : ", ") + name + " " + shortNum(p.ref(preset) / p.to_si);
  }
  return s;
}

std::string kindDefaults(PoseDistribution PosePreset::*axis) {
  std::string s;
  for (const std::string& name : posePresetNames()) {
    const PosePreset preset = posePreset(name);
    s += (s.empty() ? "" : ", ") + name + " " + distributionKindName((preset.*axis).kind);
  }
  return s;
}

}  // namespace

void addPresetFlags(ArgParser& parser, bool preset_required) {
  parser.option("preset", "NAME", "pose preset: interiornet, scannet or uniform (docs/POSE_PRESETS.md)",
                "", preset_required);
  parser.option("frames-per-scene", "K", "pool rows per generated room (default: the preset's, " +
                                             std::to_string(posePreset("interiornet").frames_per_scene) + ")");
  parser.option("pitch-kind", "KIND", "pitch distribution, uniform or normal (" +
                                          kindDefaults(&PosePreset::pitch) + ")");
  parser.option("roll-kind", "KIND", "roll distribution, uniform or normal (" +
                                         kindDefaults(&PosePreset::roll) + ")");
  parser.option("height-kind", "KIND", "height distribution, uniform or normal (" +
                                           kindDefaults(&PosePreset::height) + ")");
  for (const PresetParameter& p : presetParameters()) {
    parser.option(p.flag, "X", p.help + " (" + perPresetDefaults(p) + ")");
  }
}

PosePreset presetFromFlags(const ArgParser& parser) {
  PosePreset preset;
  try {
    preset = posePreset(parser.str("preset"));
    if (parser.isSet("pitch-kind")) preset.pitch.kind = parseDistributionKind(parser.str("pitch-kind"));
    if (parser.isSet("roll-kind")) preset.roll.kind = parseDistributionKind(parser.str("roll-kind"));
    if (parser.isSet("height-kind")) preset.height.kind = parseDistributionKind(parser.str("height-kind"));
  } catch (const InputError& e) {
    throw UsageError(e.what());
  }
  if (parser.isSet("frames-per-scene")) preset.frames_per_scene = parser.integer("frames-per-scene");
  for (const PresetParameter& p : presetParameters()) {
    if (parser.isSet(p.flag)) p.ref(preset) = parser.num(p.flag) * p.to_si;
  }
  try {
    validatePosePreset(preset);
  } catch (const InputError& e) {
    throw UsageError(e.what());
  }
  return preset;
}

std::uint64_t unsignedFlag(const ArgParser& parser, const std::string& name) {
  const std::string v = parser.str(name);
  char* end = nullptr;
  errno = 0;
  const unsigned long long n = std::strtoull(v.c_str(), &end, 10);
  if (v.empty() || v[0] == '-' || v[0] == '+' || end != v.c_str() + v.size() || errno != 0) {
    throw UsageError("--" + name + " must be an unsigned integer, got '" + v + "'");
  }
  return static_cast<std::uint64_t>(n);
}

}  // namespace cli
}  // namespace pose_aware_depth
