#pragma once
// The flags that `padepth bag-eval` and `padepth bag-to-dataset` share: the bag's topics and the
// nodelet's pose settings (--config, --pose-source, --pose-model), with one set of defaults.
#include <map>
#include <string>

#include "cli.h"
#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/ros/bag_eval.h"
#include "pose_aware_depth/ros/frame_pipeline.h"
#include "pose_aware_depth/ros/yaml_config.h"

namespace pose_aware_depth {
namespace bag_flags {

/// --image-topic, --info-topic, --gt-topic (help: `gt_help`), --imu-topic, --tf-topic, --tf-static-topic.
inline void addTopicFlags(cli::ArgParser& p, const std::string& gt_help) {
  const BagEvalTopics d;
  p.option("image-topic", "T", "rectified colour images (sensor_msgs/Image, or CompressedImage jpeg / png)", d.image)
      .option("info-topic", "T", "camera_info of the colour images", d.info)
      .option("gt-topic", "T", gt_help, d.gt)
      .option("imu-topic", "T", "sensor_msgs/Imu for --pose-source imu", d.imu)
      .option("tf-topic", "T", "tf topic", d.tf)
      .option("tf-static-topic", "T", "static tf topic", d.tf_static);
}

inline BagEvalTopics topics(const cli::ArgParser& p) {
  BagEvalTopics t;
  t.image = p.str("image-topic");
  t.info = p.str("info-topic");
  t.gt = p.str("gt-topic");
  t.imu = p.str("imu-topic");
  t.tf = p.str("tf-topic");
  t.tf_static = p.str("tf-static-topic");
  return t;
}

/// --config FILE, --pose-source, and (with_pose_model) --pose-model.
inline void addPoseFlags(cli::ArgParser& p, bool with_pose_model) {
  p.option("config", "FILE", "nodelet parameter file (key: value YAML, e.g. config/default.yaml); the flags below "
                             "override it");
  if (with_pose_model) {
    p.option("pose-source", "imu|tf|fixed|predicted", "pose given to the models (default: the config's, else imu)")
        .option("pose-model", "POSE.pt", "pose regressor for --pose-source predicted (the config's pose_model_path)");
  } else {
    p.option("pose-source", "imu|tf|fixed", "pose prior source, as the nodelet's pose_source (default: the config's, "
                                            "else imu)");
  }
}

/// Applies --config and --pose-source (and --pose-model where added) to `c`. UsageError for a bad value.
inline void applyPoseFlags(const cli::ArgParser& p, FramePipelineConfig* c, bool with_pose_model) {
  bool explicit_height_source = false;
  if (p.isSet("config")) {
    const std::string path = p.str("config");
    const std::map<std::string, YamlValue> values = readSimpleYaml(path);
    std::vector<std::string> ignored;
    applyPipelineParameters(values, path, c, &ignored);
    explicit_height_source = values.count("height_source") && !values.at("height_source").text.empty() &&
                             values.at("height_source").text != "auto";
  }
  if (p.isSet("pose-source")) {
    try {
      c->pose.source = parsePoseSource(p.str("pose-source"), "--pose-source");
    } catch (const InputError& e) {
      throw cli::UsageError(e.what());
    }
    if (!explicit_height_source) c->pose.height_source = parseHeightSource("", c->pose.source);
  }
  if (with_pose_model) {
    if (p.isSet("pose-model")) c->pose_model_path = p.str("pose-model");
    if (c->pose.source == PoseSourceKind::kPredicted && c->pose_model_path.empty()) {
      throw cli::UsageError("--pose-source predicted needs --pose-model POSE.pt (a pose regressor from `padepth train-pose`)");
    }
  }
}

}  // namespace bag_flags
}  // namespace pose_aware_depth
