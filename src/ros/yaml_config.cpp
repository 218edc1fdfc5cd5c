#include "pose_aware_depth/ros/yaml_config.h"

#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/base/printable.h"

namespace pose_aware_depth {

namespace {

std::string trim(const std::string& s) {
  const std::size_t b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  const std::size_t e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

// Removes a '#' comment that is not inside quotes.
std::string stripComment(const std::string& s) {
  char quote = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const char c = s[i];
    if (quote) {
      if (c == quote) quote = 0;
    } else if (c == '"' || c == '\'') {
      quote = c;
    } else if (c == '#' && (i == 0 || s[i - 1] == ' ' || s[i - 1] == '\t')) {
      return s.substr(0, i);
    }
  }
  return s;
}

}  // namespace

std::map<std::string, YamlValue> readSimpleYaml(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw InputError(path + ": cannot read the config file (missing? give --config with an existing YAML file)");
  std::map<std::string, YamlValue> out;
  std::string raw;
  int line = 0;
  int section_indent = -1;  // indentation of the open section header; -1: none
  while (std::getline(f, raw)) {
    ++line;
    const std::string loc = path + ":" + std::to_string(line) + ": ";
    const std::string s = stripComment(raw);
    if (trim(s).empty()) continue;
    if (trim(s) == "---" || trim(s) == "...") continue;
    const std::size_t indent = s.find_first_not_of(" ");
    if (s[indent] == '\t') throw InputError(loc + "tab indentation is not YAML; indent with spaces");
    if (section_indent >= 0 && static_cast<int>(indent) <= section_indent) section_indent = -1;
    const std::string body = trim(s);
    if (body[0] == '-' || body[0] == '[' || body[0] == '{' || body[0] == '&' || body[0] == '*' || body[0] == '|' ||
        body[0] == '>') {
      throw InputError(loc + "only 'key: value' lines are supported (no lists, flow maps, anchors or block "
                             "scalars): '" + printable(body) + "'");
    }
    const std::size_t colon = body.find(':');
    if (colon == std::string::npos || colon == 0) {
      throw InputError(loc + "expected 'key: value', got '" + printable(body) + "'");
    }
    const std::string key = trim(body.substr(0, colon));
    std::string value = trim(body.substr(colon + 1));
    if (key.find_first_of(" \"'") != std::string::npos) throw InputError(loc + "unsupported key '" + printable(key) + "'");
    if (value.empty()) {  // a section header: read the keys below it as top-level keys
      section_indent = static_cast<int>(indent);
      continue;
    }
    if (value[0] == '"' || value[0] == '\'') {
      const char q = value[0];
      if (value.size() < 2 || value.back() != q) throw InputError(loc + "unterminated quoted value for '" + printable(key) + "'");
      value = value.substr(1, value.size() - 2);
    } else if (value[0] == '[' || value[0] == '{' || value[0] == '|' || value[0] == '>' || value[0] == '&' ||
               value[0] == '*') {
      throw InputError(loc + "'" + printable(key) + "': only scalar values are supported (no lists, maps, anchors or block "
                             "scalars)");
    }
    if (out.count(key)) {
      throw InputError(loc + "'" + printable(key) + "' is given twice (first on line " + std::to_string(out[key].line) + ")");
    }
    out[key] = YamlValue{value, line};
  }
  return out;
}

void applyPipelineParameters(const std::map<std::string, YamlValue>& values, const std::string& path,
                             FramePipelineConfig* c, std::vector<std::string>* ignored) {
  auto where = [&](const std::string& key) {
    return path + ":" + std::to_string(values.at(key).line) + ": " + printable(key);
  };
  auto number = [&](const std::string& key, double* dst) {
    if (!values.count(key)) return false;
    const std::string& t = values.at(key).text;
    // YAML spells infinity .inf (e.g. imu_accel_gate_sigma: .inf disables the gate).
    if (t == ".inf" || t == ".Inf" || t == ".INF" || t == "+.inf") {
      *dst = std::numeric_limits<double>::infinity();
      return true;
    }
    if (t == "-.inf" || t == "-.Inf" || t == "-.INF") {
      *dst = -std::numeric_limits<double>::infinity();
      return true;
    }
    try {
      std::size_t used = 0;
      const double v = std::stod(t, &used);
      if (used != t.size() || !std::isfinite(v)) throw std::invalid_argument(t);
      *dst = v;
    } catch (const std::exception&) {
      throw InputError(where(key) + ": expected a number (or .inf), got '" + printable(t) + "'");
    }
    return true;
  };
  auto boolean = [&](const std::string& key, bool* dst) {
    if (!values.count(key)) return;
    const std::string& t = values.at(key).text;
    if (t == "true" || t == "True" || t == "TRUE") {
      *dst = true;
    } else if (t == "false" || t == "False" || t == "FALSE") {
      *dst = false;
    } else {
      throw InputError(where(key) + ": expected true or false, got '" + printable(t) + "'");
    }
  };
  auto text = [&](const std::string& key, std::string* dst) {
    if (values.count(key)) *dst = values.at(key).text;
  };
  auto parsed = [&](const std::string& key, auto parse) {
    try {
      parse();
    } catch (const InputError& e) {
      throw InputError(where(key) + ": " + e.what());
    }
  };

  static const char* const kUsed[] = {"pose_source", "height_source", "gravity_frame", "floor_frame",
                                      "fixed_pitch_deg", "fixed_roll_deg", "fixed_height_m", "ceiling_height",
                                      "max_pose_age", "on_stale_pose", "output_resolution", "imu_use_orientation",
                                      "imu_time_constant", "imu_accel_gate_sigma", "imu_gravity", "imu_history",
                                      "imu_max_gap", "pose_model_path", "model_path", "tf_timeout", "imu_wait",
                                      "align", "align_smoothing_s", "align_pooling", "align_ceiling_height",
                                      "floor_scale_min_support", "device"};
  for (const auto& kv : values) {
    bool used = false;
    for (const char* k : kUsed) used = used || kv.first == k;
    if (!used && ignored) ignored->push_back(kv.first);
  }

  text("model_path", &c->model_path);
  text("pose_model_path", &c->pose_model_path);
  text("device", &c->device);
  text("gravity_frame", &c->pose.gravity_frame);
  text("floor_frame", &c->pose.floor_frame);
  if (values.count("pose_source")) {
    parsed("pose_source", [&] { c->pose.source = parsePoseSource(values.at("pose_source").text); });
  }
  // height_source "" / auto follows the pose source; applied after pose_source so that order in the
  // file does not matter.
  if (values.count("height_source")) {
    parsed("height_source",
           [&] { c->pose.height_source = parseHeightSource(values.at("height_source").text, c->pose.source); });
  } else {
    c->pose.height_source = parseHeightSource("", c->pose.source);
  }
  if (values.count("on_stale_pose")) {
    parsed("on_stale_pose", [&] { c->pose.on_stale = parseStalePolicy(values.at("on_stale_pose").text); });
  }
  if (values.count("output_resolution")) {
    parsed("output_resolution",
           [&] { c->output_resolution = parseOutputResolution(values.at("output_resolution").text); });
  }
  double deg = 0.0;
  if (number("fixed_pitch_deg", &deg)) c->pose.fixed.pitch = deg * M_PI / 180.0;
  if (number("fixed_roll_deg", &deg)) c->pose.fixed.roll = deg * M_PI / 180.0;
  number("fixed_height_m", &c->pose.fixed.height);
  double ceiling = 0.0;
  if (number("ceiling_height", &ceiling)) {
    c->ceiling_m = ceiling > 0.0 ? ceiling : std::numeric_limits<double>::quiet_NaN();
  }
  number("max_pose_age", &c->pose.max_pose_age_s);
  number("tf_timeout", &c->pose.tf_timeout_s);
  number("imu_wait", &c->pose.imu_wait_s);
  boolean("imu_use_orientation", &c->pose.imu_use_orientation);
  number("imu_time_constant", &c->imu.time_constant_s);
  number("imu_accel_gate_sigma", &c->imu.accel_gate_sigma);
  number("imu_gravity", &c->imu.gravity);
  number("imu_history", &c->imu.history_s);
  number("imu_max_gap", &c->imu.max_gap_s);
  text("align", &c->align);
  number("align_smoothing_s", &c->align_smoothing_s);
  text("align_pooling", &c->align_pooling);
  number("align_ceiling_height", &c->align_ceiling_m);
  number("floor_scale_min_support", &c->floor_scale_guard.min_support_fraction);
}

}  // namespace pose_aware_depth
