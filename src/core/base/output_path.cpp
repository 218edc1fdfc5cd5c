#include "pose_aware_depth/core/base/output_path.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <system_error>
#include <utility>

#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/base/printable.h"

namespace pose_aware_depth {

namespace fs = std::filesystem;

namespace {

std::string quoted(const std::string& p) { return "'" + printable(p, 400) + "'"; }

/// `inner` lies inside the folder `outer` (both exist): replacing `outer` would remove it.
bool holds(const fs::path& outer, const fs::path& inner) {
  std::error_code ec;
  const fs::path a = fs::canonical(outer, ec);
  if (ec) return false;
  const fs::path b = fs::canonical(inner, ec);
  if (ec) return false;
  auto ia = a.begin(), ib = b.begin();
  for (; ia != a.end(); ++ia, ++ib) {
    if (ib == b.end() || *ia != *ib) return false;
  }
  return ib != b.end();
}

std::string joinNames(const std::vector<std::string>& names, std::size_t shown) {
  std::string s;
  for (std::size_t i = 0; i < names.size() && i < shown; ++i) {
    s += (i == 0 ? "" : i + 1 == names.size() ? " and " : ", ") + printable(names[i]);
  }
  if (names.size() > shown) s += " and " + std::to_string(names.size() - shown) + " more";
  return s;
}

}  // namespace

std::string withoutTrailingSlash(const std::string& path) {
  std::string p = path;
  while (p.size() > 1 && p.back() == '/') p.pop_back();
  return p;
}

std::vector<std::string> unexpectedEntries(const std::string& dir, const std::vector<std::string>& allowed) {
  std::vector<std::string> out;
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    const bool is_dir = it->is_directory(ec);
    const bool ok = std::find(allowed.begin(), allowed.end(), is_dir ? name + "/" : name) != allowed.end();
    if (!ok) out.push_back(is_dir ? name + "/" : name);
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::string describePath(const std::string& path) {
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (!fs::exists(st)) return "nothing";
  if (fs::is_directory(st)) {
    const std::vector<std::string> entries = unexpectedEntries(path, {});
    if (entries.empty()) return "an empty folder";
    return "a folder holding " + joinNames(entries, 4);
  }
  if (fs::is_regular_file(st)) {
    const auto size = fs::file_size(path, ec);
    return ec ? std::string("a file") : "a file of " + std::to_string(size) + " bytes";
  }
  return "a special file (not a plain file or folder)";
}

OutputRecogniser fileWithSignature(const std::string& signature, const std::string& kind) {
  return [signature, kind](const std::string& path) -> std::string {
    std::ifstream f(path, std::ios::binary);
    std::string head(signature.size(), '\0');
    f.read(&head[0], static_cast<std::streamsize>(head.size()));
    if (f.gcount() == static_cast<std::streamsize>(head.size()) && head == signature) return "";
    return describePath(path) + ", not " + kind;
  };
}

OutputRequest recognisedFileOutput(const std::string& flag, const std::string& path, const std::string& kind,
                                   OutputRecogniser ours) {
  OutputRequest r;
  r.flag = flag;
  r.path = path;
  r.kind = kind;
  r.ours = std::move(ours);
  return r;
}

OutputRequest fileOutput(const std::string& flag, const std::string& path, const std::string& signature,
                         const std::string& kind) {
  return recognisedFileOutput(flag, path, kind, fileWithSignature(signature, kind));
}

std::string checkOutputPath(const OutputRequest& r) {
  const std::string path = withoutTrailingSlash(r.path);
  const std::string name = r.flag + " " + quoted(path);
  if (path.empty()) throw OutputRefusedError(r.flag + ": no output path given");
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  const bool exists = fs::exists(st);
  for (const auto& in : r.inputs) {
    if (in.second.empty() || !exists || !fs::exists(in.second, ec)) continue;
    if (fs::equivalent(path, in.second, ec)) {
      throw OutputRefusedError(name + " is this run's input " + in.first + " " + quoted(in.second) +
                               ": writing there would destroy it; choose another " + r.flag);
    }
    if (fs::is_directory(st) && holds(path, in.second)) {
      throw OutputRefusedError(name + " holds this run's input " + in.first + " " + quoted(in.second) +
                               ": replacing it would destroy the input; choose another " + r.flag);
    }
  }
  if (!exists) return path;
  const std::string kind = r.kind.empty() ? std::string("its output") : r.kind;
  if (r.folder && fs::is_directory(st) && unexpectedEntries(path, {}).empty()) return path;  // empty: absent
  if (r.folder != fs::is_directory(st)) {
    throw OutputRefusedError(name + " is " + describePath(path) + ", not " + kind + ": choose a path that " +
                             "does not exist yet (padepth replaces only " + kind + " it wrote itself)");
  }
  const std::string foreign = r.ours ? r.ours(path) : describePath(path);
  if (!foreign.empty()) {
    throw OutputRefusedError(name + " exists and is " + foreign + ", which padepth did not write" +
                             (r.overwrite_flag ? " (--overwrite replaces only " + kind + " written by padepth)"
                                               : std::string(" (padepth replaces only ") + kind +
                                                     " it wrote itself)") +
                             ": choose a new " + r.flag + ", or move it away first");
  }
  if (r.overwrite_flag && !r.overwrite) {
    throw OutputRefusedError(name + " exists already (" + kind + " written by padepth): choose a new " +
                             (r.folder ? "folder" : "file") + ", or pass --overwrite to replace it");
  }
  return path;
}

}  // namespace pose_aware_depth
