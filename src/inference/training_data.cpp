// Training modes and training data sources (no Torch here).
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <set>
#include <sstream>

#include "pose_aware_depth/core/data/dataset_io.h"
#include "pose_aware_depth/core/data/depth_plausibility.h"
#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/inference/trainer.h"

namespace pose_aware_depth {

namespace {

/// Training frames whose depth is looked at before the first step (spread over the list).
constexpr std::size_t kFramesLookedAt = 16;

struct ModeRow {
  TrainMode mode;
  const char* name;
  PoseEncoding encoding;
};
const ModeRow kModes[] = {
    {TrainMode::kVanilla, "vanilla", PoseEncoding::kNone}, {TrainMode::kRs, "rs", PoseEncoding::kNone},
    {TrainMode::kCda, "cda", PoseEncoding::kNone},         {TrainMode::kPda, "pda", PoseEncoding::kNone},
    {TrainMode::kNaive, "naive", PoseEncoding::kNaive},    {TrainMode::kCpp, "cpp", PoseEncoding::kCpp},
    {TrainMode::kClip, "clip", PoseEncoding::kClip},       {TrainMode::kBoth, "both", PoseEncoding::kCpp},
    {TrainMode::kBlind, "blind", PoseEncoding::kBlind},
};

std::uint64_t fnv1a(const std::string& s) {
  std::uint64_t h = 1469598103934665603ULL;
  for (unsigned char c : s) {
    h ^= c;
    h *= 1099511628211ULL;
  }
  return h;
}

std::string hex64(std::uint64_t v) {
  char buf[17];
  std::snprintf(buf, sizeof(buf), "%016llx", static_cast<unsigned long long>(v));
  return buf;
}
}  // namespace

std::string frameListDigest(const std::vector<std::int64_t>& ids) {
  std::string text;
  for (std::int64_t id : ids) text += std::to_string(id) + "\n";
  return "fnv1a64:" + hex64(fnv1a(text));
}

const char* trainModeName(TrainMode mode) {
  for (const ModeRow& r : kModes) {
    if (r.mode == mode) return r.name;
  }
  return "?";
}

std::vector<std::string> trainModeNames() {
  std::vector<std::string> names;
  for (const ModeRow& r : kModes) names.push_back(r.name);
  return names;
}

TrainMode parseTrainMode(const std::string& name) {
  for (const ModeRow& r : kModes) {
    if (name == r.name) return r.mode;
  }
  std::string list;
  for (const ModeRow& r : kModes) list += (list.empty() ? "" : ", ") + std::string(r.name);
  throw InputError("unknown training mode '" + name + "' (valid: " + list + ")");
}

PoseEncoding trainModeEncoding(TrainMode mode) {
  for (const ModeRow& r : kModes) {
    if (r.mode == mode) return r.encoding;
  }
  return PoseEncoding::kNone;
}

bool trainModeUsesPda(TrainMode mode) { return mode == TrainMode::kPda || mode == TrainMode::kBoth; }
bool trainModeUsesCda(TrainMode mode) { return mode == TrainMode::kCda; }
bool trainModeUsesResampling(TrainMode mode) { return mode == TrainMode::kRs; }

// ---- sources ----------------------------------------------------------------------------------------

InMemorySamples::InMemorySamples(std::vector<RgbdSample> samples) : samples_(std::move(samples)) {
  for (std::size_t i = 0; i < samples_.size(); ++i) {
    validateRgbdSample(samples_[i], "in-memory training sample " + std::to_string(i));
  }
}

RgbdSample InMemorySamples::load(std::size_t index) const {
  // Shallow copy: the augmentations never write into their input.
  return samples_.at(index);
}

CameraPose InMemorySamples::truePose(std::size_t index) const { return samples_.at(index).pose; }

DatasetSamples::DatasetSamples(std::shared_ptr<const DatasetReader> reader,
                               const std::vector<std::int64_t>& ids, const std::string& list_name)
    : reader_(std::move(reader)) {
  indices_.reserve(ids.size());
  for (std::int64_t id : ids) {
    try {
      indices_.push_back(reader_->indexOfId(id));
    } catch (const InputError& e) {
      throw InputError(list_name + ": frame id " + std::to_string(id) + " is not in " + reader_->dir() +
                       "/frames.csv (is the list meant for another dataset folder?)");
    }
  }
}

RgbdSample DatasetSamples::load(std::size_t index) const {
  DatasetFrame f = reader_->frame(indices_.at(index));
  RgbdSample s;
  s.rgb = f.rgb;
  s.depth = f.depth;
  s.intrinsics = f.record.intrinsics;
  s.pose = f.record.pose;
  return s;
}

CameraPose DatasetSamples::truePose(std::size_t index) const {
  return reader_->records().at(indices_.at(index)).pose;
}

// ---- folders ----------------------------------------------------------------------------------------

std::string datasetIdFromMeta(const nlohmann::json& meta) {
  for (const char* key : {"dataset_id", "id"}) {
    if (meta.is_object() && meta.contains(key) && meta[key].is_string()) return meta[key].get<std::string>();
  }
  std::string id;
  if (meta.is_object() && meta.contains("preset") && meta["preset"].is_string()) {
    id += meta["preset"].get<std::string>() + "-";
  }
  if (meta.is_object() && meta.contains("seed") && meta["seed"].is_number_integer()) {
    id += "seed" + std::to_string(meta["seed"].get<long long>()) + "-";
  }
  return id + hex64(fnv1a(meta.dump()));
}

namespace {
namespace fs = std::filesystem;

std::string resolveList(const std::string& dir, const std::string& list, const char* which) {
  return resolveFrameListPath(dir, list, std::string(which) + " frame list", which);
}

// The list's path relative to the dataset folder when it lies inside it, else its file name.
std::string listNameInDataset(const std::string& data_dir, const std::string& list_path) {
  std::error_code ec;
  const fs::path dir = fs::weakly_canonical(fs::absolute(data_dir, ec), ec);
  const fs::path list = fs::weakly_canonical(fs::absolute(list_path, ec), ec);
  const fs::path rel = list.lexically_relative(dir);
  if (!rel.empty() && *rel.begin() != "..") return rel.generic_string();
  return list.filename().string();
}

std::set<int> scenesOf(const DatasetReader& reader, const std::vector<std::int64_t>& ids) {
  std::set<int> scenes;
  for (std::int64_t id : ids) scenes.insert(reader.records()[reader.indexOfId(id)].scene_id);
  return scenes;
}
}  // namespace

TrainingData openTrainingData(const std::string& data_dir, const std::string& train_list,
                              const std::string& val_list) {
  std::error_code ec;
  if (data_dir.empty()) throw InputError("no data folder given (--data DIR)");
  if (!fs::exists(data_dir, ec)) {
    throw InputError("data folder '" + data_dir + "' does not exist (make one with `padepth synth`)");
  }
  if (!fs::is_directory(data_dir, ec)) {
    throw InputError("data folder '" + data_dir + "' is not a folder (give the dataset folder holding "
                     "frames.csv, rgb/ and depth/)");
  }
  auto reader = std::make_shared<const DatasetReader>(data_dir);
  TrainingData data;
  const std::string train_path = resolveList(data_dir, train_list, "train");
  const std::string val_path = resolveList(data_dir, val_list, "val");
  const std::vector<std::int64_t> train_ids = readFrameList(train_path);
  const std::vector<std::int64_t> val_ids = readFrameList(val_path);
  if (train_ids.empty()) throw InputError(train_path + ": the training frame list is empty");
  if (val_ids.empty()) throw InputError(val_path + ": the validation frame list is empty");
  data.train = std::make_shared<DatasetSamples>(reader, train_ids, train_path);
  data.val = std::make_shared<DatasetSamples>(reader, val_ids, val_path);

  // The frames are looked at before the first step: depth that cannot be right (all invalid, or in
  // the wrong unit) would train to NaN and fail only at validation, after the compute is spent.
  {
    DepthPlausibility plausibility;
    const std::size_t n = train_ids.size(), m = std::min<std::size_t>(n, kFramesLookedAt);
    for (std::size_t j = 0; j < m; ++j) {
      const std::size_t i = m == 1 ? 0 : j * (n - 1) / (m - 1);
      plausibility.add(reader->frame(reader->indexOfId(train_ids[i])).depth);
    }
    const std::string problem = plausibility.problem(train_path + " (" + std::to_string(m) + " frames of " +
                                                     data_dir + " looked at)");
    if (!problem.empty()) throw InputError(problem + "; not training on it (fix or regenerate the dataset)");
  }
  const std::set<std::int64_t> train_set(train_ids.begin(), train_ids.end());
  for (std::int64_t id : val_ids) {
    if (train_set.count(id)) {
      throw InputError(val_path + ": frame id " + std::to_string(id) + " is also in the training list " +
                       train_path + "; validation frames must not be trained on (split by scene)");
    }
  }
  const std::set<int> train_scenes = scenesOf(*reader, train_ids);
  const std::set<int> val_scenes = scenesOf(*reader, val_ids);
  int shared = 0;
  for (int s : val_scenes) shared += static_cast<int>(train_scenes.count(s));

  nlohmann::json& r = data.record;
  // Names and digests only, never a machine path: a shipped contract must not say where it was built.
  // The lists are named relative to the dataset folder where they lie in it (splits/train.txt), so
  // `padepth eval` on the same dataset (same id) finds them again wherever the dataset is.
  r["folder"] = fs::absolute(data_dir, ec).lexically_normal().filename().string();
  r["id"] = datasetIdFromMeta(reader->meta());
  r["meta_digest"] = "fnv1a64:" + hex64(fnv1a(reader->meta().dump()));
  r["frames"] = reader->size();
  r["train_list"] = listNameInDataset(data_dir, train_path);
  r["train_list_digest"] = frameListDigest(train_ids);
  r["train_count"] = train_ids.size();
  r["train_scenes"] = train_scenes.size();
  r["val_list"] = listNameInDataset(data_dir, val_path);
  r["val_list_digest"] = frameListDigest(val_ids);
  r["val_count"] = val_ids.size();
  r["val_scenes"] = val_scenes.size();
  r["scenes_in_both"] = shared;
  return data;
}

}  // namespace pose_aware_depth
