#include "pose_aware_depth/core/synth/pose_pool_io.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>

#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/base/printable.h"
#include "pose_aware_depth/core/base/staged_file.h"

namespace pose_aware_depth {
namespace {

constexpr const char* kHeader = "id,scene_id,x,y,z,yaw_rad,pitch_rad,roll_rad";
constexpr int kColumns = 8;

std::string trim(const std::string& s) {
  size_t a = 0, b = s.size();
  while (a < b && (s[a] == ' ' || s[a] == '\t')) ++a;
  while (b > a && (s[b - 1] == ' ' || s[b - 1] == '\t')) --b;
  return s.substr(a, b - a);
}

std::vector<std::string> splitFields(const std::string& line) {
  std::vector<std::string> out;
  size_t start = 0;
  for (;;) {
    const size_t comma = line.find(',', start);
    out.push_back(trim(line.substr(start, comma == std::string::npos ? std::string::npos : comma - start)));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

bool validKey(const std::string& k) {
  if (k.empty()) return false;
  for (char c : k) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '_' || c == '.' || c == '-';
    if (!ok) return false;
  }
  return true;
}

bool parseInt64(const std::string& s, long long* out) {
  if (s.empty()) return false;
  char* end = nullptr;
  errno = 0;
  const long long v = std::strtoll(s.c_str(), &end, 10);
  if (end != s.c_str() + s.size() || errno != 0) return false;
  *out = v;
  return true;
}

bool parseUint64(const std::string& s, std::uint64_t* out) {
  if (s.empty() || s[0] == '-' || s[0] == '+') return false;
  char* end = nullptr;
  errno = 0;
  const unsigned long long v = std::strtoull(s.c_str(), &end, 10);
  if (end != s.c_str() + s.size() || errno != 0) return false;
  *out = static_cast<std::uint64_t>(v);
  return true;
}

bool parseFinite(const std::string& s, double* out) {
  if (s.empty()) return false;
  char* end = nullptr;
  // errno is not consulted: ERANGE also flags subnormals, which %.17g writes and must read back.
  const double v = std::strtod(s.c_str(), &end);
  if (end != s.c_str() + s.size() || !std::isfinite(v)) return false;
  *out = v;
  return true;
}

std::string num17(double v) {
  char buf[40];
  std::snprintf(buf, sizeof(buf), "%.17g", v);
  return buf;
}

[[noreturn]] void fail(const std::string& path, int line, const std::string& what) {
  std::ostringstream s;
  s << path << ":" << line << ": " << what;
  throw InputError(s.str());
}

// SceneParams fields recorded in a pool's metadata. Keep in step with scene.h: a field missing
// here is not carried from `padepth poses` to the renderer.
struct SceneField {
  const char* key;
  double SceneParams::*real = nullptr;
  int SceneParams::*integer = nullptr;
  bool SceneParams::*boolean = nullptr;
};
const std::vector<SceneField>& sceneFields() {
  static const std::vector<SceneField> f = {
      {"scene.min_ceiling_m", &SceneParams::min_ceiling_m},
      {"scene.max_ceiling_m", &SceneParams::max_ceiling_m},
      {"scene.empty_room", nullptr, nullptr, &SceneParams::empty_room},
      {"scene.empty_room_ceiling_m", &SceneParams::empty_room_ceiling_m},
      {"scene.min_room_side_m", &SceneParams::min_room_side_m},
      {"scene.max_room_side_m", &SceneParams::max_room_side_m},
      {"scene.max_alcoves", nullptr, &SceneParams::max_alcoves},
      {"scene.furniture_per_10m2", &SceneParams::furniture_per_10m2},
      {"scene.max_wall_items", nullptr, &SceneParams::max_wall_items},
      // Written only when non-zero, so pools without realism options are byte-identical to earlier ones.
      {"scene.realism", nullptr, &SceneParams::realism},
  };
  return f;
}

}  // namespace

bool PosePoolMeta::has(const std::string& key) const {
  for (const auto& kv : entries) {
    if (kv.first == key) return true;
  }
  return false;
}

std::string PosePoolMeta::get(const std::string& key, const std::string& fallback) const {
  for (const auto& kv : entries) {
    if (kv.first == key) return kv.second;
  }
  return fallback;
}

void PosePoolMeta::set(const std::string& key, const std::string& value) {
  if (!validKey(key)) throw InputError("pose pool metadata key '" + key + "' must be [A-Za-z0-9_.-]+");
  if (value.find('\n') != std::string::npos || value.find('\r') != std::string::npos) {
    throw InputError("pose pool metadata value for '" + key + "' must be one line");
  }
  const std::string v = trim(value);
  for (auto& kv : entries) {
    if (kv.first == key) {
      kv.second = v;
      return;
    }
  }
  entries.emplace_back(key, v);
}

const char* posePoolCsvHeader() { return kHeader; }

OutputRequest posePoolCsvOutput(const std::string& flag, const std::string& path) {
  return recognisedFileOutput(flag, path, "a pose CSV", [](const std::string& p) -> std::string {
    std::ifstream f(p, std::ios::binary);
    std::string line;
    for (int i = 0; i < 1000 && std::getline(f, line); ++i) {
      if (!line.empty() && line.back() == '\r') line.pop_back();
      if (line.rfind("# ", 0) == 0) continue;
      if (line == kHeader) return "";
      break;
    }
    return describePath(p) + ", not a pose CSV (no '" + kHeader + "' header)";
  });
}

void writePosePoolCsv(const std::string& path, const std::vector<PoseSample>& rows,
                      const PosePoolMeta& meta) {
  std::ostringstream o;
  for (const auto& kv : meta.entries) o << "# " << kv.first << "=" << kv.second << "\n";
  o << kHeader << "\n";
  for (const PoseSample& r : rows) {
    const double v[6] = {r.position.x(), r.position.y(), r.position.z(), r.yaw, r.pitch, r.roll};
    for (double x : v) {
      if (!std::isfinite(x)) {
        throw InputError("cannot write pose pool '" + path + "': row id " + std::to_string(r.id) +
                         " has a non-finite value");
      }
    }
    o << r.id << "," << r.scene_id;
    for (double x : v) o << "," << num17(x);
    o << "\n";
  }
  StagedFile staged(path);  // complete or absent: written under a temporary name, then renamed
  std::ofstream f(staged.path(), std::ios::binary | std::ios::trunc);
  if (!f) throw InputError("cannot write pose pool '" + path + "': cannot open it for writing");
  const std::string text = o.str();
  f.write(text.data(), static_cast<std::streamsize>(text.size()));
  f.close();
  if (!f) throw InputError("cannot write pose pool '" + path + "': write failed (disk full?)");
  staged.commit();
}

PosePool readPosePoolCsv(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) {
    throw InputError("cannot read pose pool '" + path +
                     "': no such file or not readable (write one with padepth poses)");
  }
  PosePool pool;
  std::map<long long, int> id_line;
  bool have_header = false;
  std::string line;
  int line_no = 0;
  while (std::getline(f, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (trim(line).empty()) continue;
    if (!have_header) {
      if (line[0] == '#') {
        const std::string body = trim(line.substr(1));
        const size_t eq = body.find('=');
        if (eq == std::string::npos || !validKey(trim(body.substr(0, eq)))) {
          fail(path, line_no, "metadata line must read '# key=value' with key [A-Za-z0-9_.-]+");
        }
        pool.meta.set(trim(body.substr(0, eq)), body.substr(eq + 1));
        continue;
      }
      const std::vector<std::string> h = splitFields(line);
      std::string joined;
      for (size_t i = 0; i < h.size(); ++i) joined += (i ? "," : "") + h[i];
      if (joined != kHeader) {
        fail(path, line_no, std::string("expected the header row '") + kHeader + "', got '" + printable(line) + "'");
      }
      have_header = true;
      continue;
    }
    const std::vector<std::string> c = splitFields(line);
    if (static_cast<int>(c.size()) != kColumns) {
      fail(path, line_no, "expected " + std::to_string(kColumns) + " comma-separated fields (" +
                              kHeader + "), got " + std::to_string(c.size()));
    }
    PoseSample r;
    long long id = 0, scene = 0;
    if (!parseInt64(c[0], &id)) fail(path, line_no, "id '" + printable(c[0]) + "' is not an integer");
    if (!parseInt64(c[1], &scene) || scene < 0 || scene > 2147483647LL) {
      fail(path, line_no, "scene_id '" + printable(c[1]) + "' is not an integer in [0, 2147483647]");
    }
    static const char* names[6] = {"x", "y", "z", "yaw_rad", "pitch_rad", "roll_rad"};
    double v[6];
    for (int k = 0; k < 6; ++k) {
      if (!parseFinite(c[2 + k], &v[k])) {
        fail(path, line_no, std::string(names[k]) + " '" + printable(c[2 + k]) + "' is not a finite number");
      }
    }
    if (v[4] < 0.0 || v[4] > M_PI) fail(path, line_no, "pitch_rad " + printable(c[6]) + " is outside [0, pi]");
    if (v[5] < -M_PI || v[5] > M_PI) fail(path, line_no, "roll_rad " + printable(c[7]) + " is outside [-pi, pi]");
    const auto seen = id_line.find(id);
    if (seen != id_line.end()) {
      fail(path, line_no, "duplicate id " + printable(c[0]) + " (first on line " + std::to_string(seen->second) + ")");
    }
    id_line[id] = line_no;
    r.id = id;
    r.scene_id = static_cast<int>(scene);
    r.position = Eigen::Vector3d(v[0], v[1], v[2]);
    r.yaw = v[3];
    r.pitch = v[4];
    r.roll = v[5];
    pool.rows.push_back(r);
  }
  if (f.bad()) fail(path, line_no, "read error");
  if (!have_header) {
    fail(path, line_no, std::string("no header row '") + kHeader + "' (empty file or not a pose pool)");
  }
  return pool;
}

PosePoolMeta makePosePoolMeta(const PosePreset& preset, std::uint64_t seed, int count,
                              const SceneParams& scene_params) {
  PosePoolMeta m;
  m.set("generator", std::string("padepth poses ") + PADEPTH_VERSION);
  m.set("preset", preset.name);
  m.set("seed", std::to_string(seed));
  m.set("scene_seed", std::to_string(seed));
  m.set("count", std::to_string(count));
  m.set("frames_per_scene", std::to_string(preset.frames_per_scene));
  m.set("preset.pitch-kind", distributionKindName(preset.pitch.kind));
  m.set("preset.roll-kind", distributionKindName(preset.roll.kind));
  m.set("preset.height-kind", distributionKindName(preset.height.kind));
  PosePreset copy = preset;
  for (const PresetParameter& p : presetParameters()) {
    m.set("preset." + p.flag, num17(p.ref(copy) / p.to_si));
  }
  for (const SceneField& f : sceneFields()) {
    if (f.real) m.set(f.key, num17(scene_params.*f.real));
    if (f.integer && !(f.integer == &SceneParams::realism && scene_params.realism == 0)) {
      m.set(f.key, std::to_string(scene_params.*f.integer));
    }
    if (f.boolean) m.set(f.key, scene_params.*f.boolean ? "true" : "false");
  }
  return m;
}

bool posePoolSceneSeed(const PosePoolMeta& meta, std::uint64_t* scene_seed, const std::string& source) {
  if (!meta.has("scene_seed")) return false;
  const std::string v = meta.get("scene_seed");
  if (!parseUint64(v, scene_seed)) {
    throw InputError(source + ": metadata scene_seed '" + printable(v) + "' is not an unsigned 64-bit integer");
  }
  return true;
}

SceneParams posePoolSceneParams(const PosePoolMeta& meta, const SceneParams& defaults,
                                const std::string& source) {
  SceneParams p = defaults;
  for (const SceneField& f : sceneFields()) {
    if (!meta.has(f.key)) continue;
    const std::string v = meta.get(f.key);
    const std::string bad = source + ": metadata " + f.key + " '" + printable(v) + "' is not ";
    if (f.real) {
      double d;
      if (!parseFinite(v, &d)) throw InputError(bad + "a finite number");
      p.*f.real = d;
    } else if (f.integer) {
      long long n;
      if (!parseInt64(v, &n) || n < -2147483647LL || n > 2147483647LL) throw InputError(bad + "an integer");
      p.*f.integer = static_cast<int>(n);
    } else if (f.boolean) {
      if (v == "true" || v == "1") p.*f.boolean = true;
      else if (v == "false" || v == "0") p.*f.boolean = false;
      else throw InputError(bad + "true or false");
    }
  }
  return p;
}

}  // namespace pose_aware_depth
