#pragma once
// Command-line flags of the pose presets (pose_presets.h), shared by `padepth poses` and any verb
// that generates a pool itself (e.g. `padepth synth --preset`): one table, so every verb documents
// and parses the overrides the same way.
#include <cstdint>
#include <string>

#include "cli.h"
#include "pose_aware_depth/core/synth/pose_presets.h"

namespace pose_aware_depth {
namespace cli {

/// Declares --preset (required when `preset_required`), --frames-per-scene, --pitch-kind,
/// --roll-kind, --height-kind and one flag per presetParameters() entry (deg / m); the help of each
/// lists every preset's default.
void addPresetFlags(ArgParser& parser, bool preset_required = true);

/// The preset named by --preset with the given overrides applied and validated. UsageError for an
/// unknown preset, a bad kind or a parameter that fails validatePosePreset.
PosePreset presetFromFlags(const ArgParser& parser);

/// An unsigned 64-bit flag value (seeds); UsageError naming the flag otherwise.
std::uint64_t unsignedFlag(const ArgParser& parser, const std::string& name);

}  // namespace cli
}  // namespace pose_aware_depth
