#pragma once
// Pose pool CSV files (written by `padepth poses` and `padepth subset`, read by `padepth subset`
// and `padepth synth --poses`).
//
// Format:
//   # key=value            zero or more metadata lines, before the header only
//   id,scene_id,x,y,z,yaw_rad,pitch_rad,roll_rad
//   0,0,1.25,-0.5,1.42,0.3,1.6,0.01
//   ...
// x, y, z: camera centre in the world (z up, floor z = 0, m; z is the height); yaw, pitch, roll in
// rad as in PoseSample / CONVENTIONS.md. Numbers are written with 17 significant digits, so a
// round trip is exact. Spaces around fields and CRLF line ends are accepted; empty lines are
// skipped. pandas reads it with read_csv(path, comment='#').
//
// Metadata keys written by the generator (pose_presets.h): generator, preset, seed, scene_seed,
// frames_per_scene, count, preset.<flag> for every preset parameter, scene.<field> for every
// SceneParams field. A renderer must build scene_id's room as makeScene(scene_seed, scene_id,
// posePoolSceneParams(meta)) or the cameras may end up inside furniture.
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "pose_aware_depth/core/base/output_path.h"
#include "pose_aware_depth/core/synth/pose_presets.h"
#include "pose_aware_depth/core/synth/pose_sample.h"
#include "pose_aware_depth/core/synth/scene.h"

namespace pose_aware_depth {

/// Ordered key/value pairs; keys are [A-Za-z0-9_.-]+, values one line without leading/trailing
/// spaces.
struct PosePoolMeta {
  std::vector<std::pair<std::string, std::string>> entries;
  bool has(const std::string& key) const;
  /// The value, or `fallback` when the key is absent.
  std::string get(const std::string& key, const std::string& fallback = "") const;
  /// Replaces an existing key's value or appends it. InputError for a bad key or a value with a
  /// line break.
  void set(const std::string& key, const std::string& value);
};

struct PosePool {
  std::vector<PoseSample> rows;
  PosePoolMeta meta;
};

/// The header row (without line end).
const char* posePoolCsvHeader();
/// The output request (output_path.h) for a pose CSV: an existing file is replaced only when it is a
/// pose CSV (its first line after the "# key=value" metadata is the header above).
OutputRequest posePoolCsvOutput(const std::string& flag, const std::string& path);

/// Writes the file (meta lines, header, one row per sample). InputError naming the path when it
/// cannot be written or when a row is not finite.
void writePosePoolCsv(const std::string& path, const std::vector<PoseSample>& rows,
                      const PosePoolMeta& meta = {});

/// Reads a pool. InputError "<path>:<line>: <problem>" for a missing or unreadable file, a missing
/// or wrong header, a row with the wrong number of fields, a field that is not a (finite) number,
/// a negative scene_id, pitch outside [0, pi], roll outside [-pi, pi], a duplicate id (naming the
/// first line with it) or a malformed metadata line.
PosePool readPosePoolCsv(const std::string& path);

/// Metadata that records how a pool was generated (see the keys above).
PosePoolMeta makePosePoolMeta(const PosePreset& preset, std::uint64_t seed, int count,
                              const SceneParams& scene_params);

/// scene_seed from the metadata; false when absent. InputError (naming `source`, e.g. the file)
/// when present but not an unsigned 64-bit integer.
bool posePoolSceneSeed(const PosePoolMeta& meta, std::uint64_t* scene_seed,
                       const std::string& source = "pose pool");
/// SceneParams from the scene.* keys; absent keys keep `defaults`' values. InputError naming
/// `source` and the key for an unparsable value.
SceneParams posePoolSceneParams(const PosePoolMeta& meta, const SceneParams& defaults = {},
                                const std::string& source = "pose pool");

}  // namespace pose_aware_depth
