// libzip behind ZipArchive (zip_archive.h).
#include "zip_archive.h"

#include <zip.h>

#include <sstream>

#include "pose_aware_depth/core/base/error.h"

namespace pose_aware_depth {
namespace furniture_detail {

struct ZipArchive::Handle {
  zip_t* zip = nullptr;
};

ZipArchive::ZipArchive(const std::string& path) : path_(path), handle_(new Handle) {
  int code = 0;
  handle_->zip = zip_open(path.c_str(), ZIP_RDONLY | ZIP_CHECKCONS, &code);
  if (!handle_->zip) {
    zip_error_t err;
    zip_error_init_with_code(&err, code);
    std::string why = zip_error_strerror(&err);
    zip_error_fini(&err);
    throw InputError(path + ": cannot open as a zip archive (" + why + ")");
  }
}

ZipArchive::~ZipArchive() {
  if (handle_->zip) zip_discard(handle_->zip);
}

std::vector<std::string> ZipArchive::names() const {
  std::vector<std::string> out;
  const zip_int64_t n = zip_get_num_entries(handle_->zip, 0);
  for (zip_int64_t i = 0; i < n; ++i) {
    const char* name = zip_get_name(handle_->zip, static_cast<zip_uint64_t>(i), 0);
    if (name) out.emplace_back(name);
  }
  return out;
}

std::string ZipArchive::normalise(const std::string& name) {
  std::vector<std::string> parts;
  std::string part;
  std::string text = name;
  for (char& c : text)
    if (c == '\\') c = '/';
  std::stringstream ss(text);
  while (std::getline(ss, part, '/')) {
    if (part.empty() || part == ".") continue;
    if (part == "..") {
      if (!parts.empty()) parts.pop_back();
      continue;
    }
    parts.push_back(part);
  }
  std::string out;
  for (const std::string& p : parts) out += (out.empty() ? "" : "/") + p;
  return out;
}

bool ZipArchive::exists(const std::string& name) const {
  return zip_name_locate(handle_->zip, normalise(name).c_str(), 0) >= 0;
}

bool ZipArchive::read(const std::string& name, std::string* out, std::string* error,
                      std::uint64_t max_bytes) const {
  const std::string member = normalise(name);
  zip_stat_t st;
  zip_stat_init(&st);
  if (zip_stat(handle_->zip, member.c_str(), 0, &st) != 0 || !(st.valid & ZIP_STAT_SIZE)) {
    *error = member + ": not in " + path_;
    return false;
  }
  if (st.size > max_bytes) {
    *error = member + ": " + std::to_string(st.size) + " bytes, more than the limit of " +
             std::to_string(max_bytes);
    return false;
  }
  zip_file_t* f = zip_fopen_index(handle_->zip, st.index, 0);
  if (!f) {
    *error = member + ": cannot open (" + std::string(zip_strerror(handle_->zip)) + ")";
    return false;
  }
  out->resize(static_cast<std::size_t>(st.size));
  zip_uint64_t done = 0;
  while (done < st.size) {
    const zip_int64_t r = zip_fread(f, &(*out)[done], st.size - done);
    if (r <= 0) break;
    done += static_cast<zip_uint64_t>(r);
  }
  // libzip checks the CRC when a read reaches the member's end: one more read must return 0, not an
  // error, or the member is damaged.
  char probe;
  const bool failed = done != st.size || zip_fread(f, &probe, 1) != 0;
  std::string why = failed ? zip_file_strerror(f) : "";
  zip_fclose(f);
  if (failed) {
    *error = member + ": damaged (" + why + ")";
    return false;
  }
  return true;
}

}  // namespace furniture_detail
}  // namespace pose_aware_depth
