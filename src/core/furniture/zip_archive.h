#pragma once
// Private to core/furniture: read-only access to the members of a zip file (a Sweet Home 3D .sh3f
// catalogue) through libzip, without extracting it. One ZipArchive is used by one thread at a time
// (libzip handles are not thread-safe); loaders on several threads open one each.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace pose_aware_depth {
namespace furniture_detail {

class ZipArchive {
 public:
  /// Opens `path`; InputError naming the file and libzip's reason when it is missing or not a zip.
  explicit ZipArchive(const std::string& path);
  ~ZipArchive();
  ZipArchive(const ZipArchive&) = delete;
  ZipArchive& operator=(const ZipArchive&) = delete;

  const std::string& path() const { return path_; }
  /// Member names as stored ("dir/file.obj", no leading slash).
  std::vector<std::string> names() const;
  /// True when the member exists. `name` may start with '/' and contain "." / ".." segments.
  bool exists(const std::string& name) const;
  /// The member's bytes; false with *error set when it is absent, too large (max_bytes) or damaged
  /// (a CRC or inflate error).
  bool read(const std::string& name, std::string* out, std::string* error,
            std::uint64_t max_bytes = 256u << 20) const;

  /// "a/./b/../c" -> "a/c", leading '/' and backslashes removed: the form names() uses.
  static std::string normalise(const std::string& name);

 private:
  std::string path_;
  struct Handle;
  std::unique_ptr<Handle> handle_;
};

}  // namespace furniture_detail
}  // namespace pose_aware_depth
