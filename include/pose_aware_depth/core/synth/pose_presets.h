#pragma once
// Camera-pose presets and pose-pool generation (issue 3). A pool is a list of (scene, camera pose)
// rows, nothing rendered; subsets are drawn from it (subset_sampler.h) and only they are rendered.
//
// Units: everything in these structs is SI (angles in rad, heights in m). The command line takes
// degrees (flags ending in -deg) and converts through presetParameters().
//
// A preset's pitch, roll and height each follow a PoseDistribution; yaw is always uniform in
// [-pi, pi). docs/POSE_PRESETS.md lists the presets with their histograms.
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "pose_aware_depth/core/synth/pose_sample.h"
#include "pose_aware_depth/core/synth/scene.h"

namespace pose_aware_depth {

/// Distribution of one pose parameter, always truncated to [min, max] (by rejection).
///  - kUniform: uniform on [min, max] (mean, sd and the tail are unused).
///  - kNormal: with probability 1 - tail_weight a normal (mean, sd), otherwise a wider "tail"
///    normal (tail_mean, tail_sd); either is redrawn until it falls in [min, max].
/// The height's [min, max] is further narrowed per room (see generatePosePool).
struct PoseDistribution {
  enum class Kind { kUniform, kNormal };
  Kind kind = Kind::kUniform;
  double min = 0.0;
  double max = 0.0;
  double mean = 0.0;
  double sd = 0.0;
  double tail_weight = 0.0;  ///< in [0, 1]
  double tail_mean = 0.0;
  double tail_sd = 0.0;
};

struct PosePreset {
  std::string name;
  PoseDistribution pitch;   ///< rad, within [0, pi] (CONVENTIONS.md: pi/2 = horizontal)
  PoseDistribution roll;    ///< rad, within (-pi, pi]
  PoseDistribution height;  ///< m above the floor (camera centre z)
  /// Cameras keep at least this distance (m) from every surface: walls, furniture, floor and
  /// ceiling (isCameraPositionFree). Also the lowest possible height.
  double clearance_m = 0.25;
  /// Heights are kept at most ceiling - max(ceiling_margin_m, clearance_m) in each room.
  double ceiling_margin_m = 0.25;
  /// Rows per generated room; row i is in scene i / frames_per_scene.
  int frames_per_scene = 30;
};

/// "interiornet", "scannet", "uniform".
std::vector<std::string> posePresetNames();
/// The named preset with its default parameters; InputError listing the names otherwise.
PosePreset posePreset(const std::string& name);
/// Throws InputError naming the first bad parameter (e.g. "pitch sd must be > 0"); call after
/// applying overrides.
void validatePosePreset(const PosePreset& preset);

/// One overridable numeric preset parameter, for the command line and the docs. The flag value
/// times `to_si` is the SI value stored through `ref` (to_si = pi/180 for -deg flags).
struct PresetParameter {
  std::string flag;   ///< e.g. "pitch-mean-deg"
  std::string help;
  double to_si = 1.0;
  std::function<double&(PosePreset&)> ref;
};
/// Every numeric parameter (pitch/roll/height min, max, mean, sd, tail-weight, tail-mean, tail-sd;
/// clearance-m; ceiling-margin-m). The distribution kinds and frames_per_scene are not in it.
const std::vector<PresetParameter>& presetParameters();
/// "uniform" / "normal" and back (InputError for other names).
const char* distributionKindName(PoseDistribution::Kind kind);
PoseDistribution::Kind parseDistributionKind(const std::string& name);
/// Human-readable parameter listing (display units: deg and m), one line per axis.
std::string describePosePreset(const PosePreset& preset);

/// Draws one value of `dist` restricted to [max(lo, dist.min), min(hi, dist.max)]. If that
/// interval is empty, the end of the hard limits [lo, hi] nearest to the preset's range is
/// returned (e.g. hi when the room's ceiling is below dist.min). Rejection is bounded (256 tries, then a
/// uniform draw on the interval), so far-tail truncations stay finite. `uniform01` returns [0, 1)
/// and `normal01` a standard normal; they come from the caller's generator.
double samplePoseDistribution(const PoseDistribution& dist, double lo, double hi,
                              const std::function<double()>& uniform01,
                              const std::function<double()>& normal01);

/// Generates `count` pool rows. Row i (id = i) lies in scene_id = i / frames_per_scene (the
/// preset's); the scenes are makeScene(seed, scene_id, scene_params), so whoever renders the pool
/// must use the same seed and scene parameters (the pool CSV records both, pose_pool_io.h).
/// Per row: yaw uniform; pitch and roll from the preset; height from the preset restricted to
/// [clearance, min(height.max, ceiling - max(ceiling_margin, clearance))] of that room; x, y uniform
/// in the room's sceneFreeBounds, redrawn until isCameraPositionFree(scene, p, clearance_m) (up to
/// 200 x, y draws per height, then a new height, 20 heights). Every row has its own random stream
/// keyed by (seed, row), so the result is the same for any `threads` (0 = hardware concurrency).
/// Throws InputError for count < 0, an invalid preset, or a room where no free position is found
/// (names the scene and suggests a smaller --clearance-m).
std::vector<PoseSample> generatePosePool(const PosePreset& preset, int count, std::uint64_t seed,
                                         const SceneParams& scene_params = {}, int threads = 0);

/// The room of a scene id as the pose presets see it. Rooms other than makeScene's give a Scene
/// with their footprint, walls and obstacle boxes (a furnished room's proxy, furnished_room.h).
/// Called from several threads at once; must be a pure function of the scene id.
using SceneSource = std::function<Scene(int scene_id)>;
/// The same rows as above, drawn in the rooms of `scenes` (the overload above is this one with
/// scenes = makeScene(seed, id, scene_params)).
std::vector<PoseSample> generatePosePoolIn(const PosePreset& preset, int count, std::uint64_t seed,
                                           const SceneSource& scenes, int threads = 0);

}  // namespace pose_aware_depth
