// Java .properties parsing (java_properties.h).
#include "java_properties.h"

#include <cstdint>
#include <vector>

namespace pose_aware_depth {
namespace furniture_detail {
namespace {

void appendUtf8(std::uint32_t cp, std::string* out) {
  if (cp < 0x80) {
    out->push_back(static_cast<char>(cp));
  } else if (cp < 0x800) {
    out->push_back(static_cast<char>(0xC0 | (cp >> 6)));
    out->push_back(static_cast<char>(0x80 | (cp & 0x3F)));
  } else if (cp < 0x10000) {
    out->push_back(static_cast<char>(0xE0 | (cp >> 12)));
    out->push_back(static_cast<char>(0x80 | ((cp >> 6) & 0x3F)));
    out->push_back(static_cast<char>(0x80 | (cp & 0x3F)));
  } else {
    out->push_back(static_cast<char>(0xF0 | (cp >> 18)));
    out->push_back(static_cast<char>(0x80 | ((cp >> 12) & 0x3F)));
    out->push_back(static_cast<char>(0x80 | ((cp >> 6) & 0x3F)));
    out->push_back(static_cast<char>(0x80 | (cp & 0x3F)));
  }
}

int hexValue(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

bool isBlank(char c) { return c == ' ' || c == '\t' || c == '\f'; }

/// Physical lines joined into logical lines (a line ending in an odd number of backslashes
/// continues on the next, whose leading blanks are dropped). Comment lines are removed.
std::vector<std::string> logicalLines(const std::string& text) {
  std::vector<std::string> out;
  std::string current;
  bool continuing = false;
  std::size_t i = 0;
  while (i <= text.size()) {
    std::size_t end = text.find_first_of("\r\n", i);
    if (end == std::string::npos) end = text.size();
    std::string line = text.substr(i, end - i);
    i = end + 1;
    if (end < text.size() && text[end] == '\r' && i < text.size() && text[i] == '\n') ++i;
    std::size_t start = 0;
    while (start < line.size() && isBlank(line[start])) ++start;
    line = line.substr(start);
    if (!continuing && (line.empty() || line[0] == '#' || line[0] == '!')) {
      if (end >= text.size()) break;
      continue;
    }
    std::size_t slashes = 0;
    while (slashes < line.size() && line[line.size() - 1 - slashes] == '\\') ++slashes;
    const bool continues = slashes % 2 == 1;
    if (continues) line.pop_back();
    current += line;
    continuing = continues;
    if (!continuing) {
      out.push_back(current);
      current.clear();
    }
    if (end >= text.size()) break;
  }
  if (!current.empty()) out.push_back(current);
  return out;
}

/// Unescapes text[begin, end) into UTF-8 (ISO-8859-1 bytes become their code points).
std::string unescape(const std::string& s, std::size_t begin, std::size_t end) {
  std::string out;
  std::uint32_t high_surrogate = 0;
  for (std::size_t i = begin; i < end; ++i) {
    std::uint32_t cp = static_cast<unsigned char>(s[i]);
    if (s[i] == '\\' && i + 1 < end) {
      const char e = s[++i];
      if (e == 'u') {
        int v = 0;
        bool ok = i + 4 < end;  // four hex digits at i + 1 .. i + 4
        for (int k = 1; ok && k <= 4; ++k) {
          const int h = hexValue(s[i + k]);
          if (h < 0) ok = false;
          else v = v * 16 + h;
        }
        if (ok) {
          i += 4;
          cp = static_cast<std::uint32_t>(v);
          if (cp >= 0xD800 && cp < 0xDC00) {
            high_surrogate = cp;
            continue;
          }
          if (cp >= 0xDC00 && cp < 0xE000 && high_surrogate) {
            cp = 0x10000 + ((high_surrogate - 0xD800) << 10) + (cp - 0xDC00);
          }
          high_surrogate = 0;
          appendUtf8(cp, &out);
          continue;
        }
        cp = 'u';
      } else if (e == 't') {
        cp = '\t';
      } else if (e == 'n') {
        cp = '\n';
      } else if (e == 'r') {
        cp = '\r';
      } else if (e == 'f') {
        cp = '\f';
      } else {
        cp = static_cast<unsigned char>(e);
      }
    }
    high_surrogate = 0;
    appendUtf8(cp, &out);
  }
  return out;
}

}  // namespace

std::map<std::string, std::string> parseJavaProperties(const std::string& text) {
  std::map<std::string, std::string> out;
  for (const std::string& line : logicalLines(text)) {
    // The key ends at the first unescaped '=', ':' or blank.
    std::size_t k = 0;
    while (k < line.size()) {
      if (line[k] == '\\') {
        k += 2;
        continue;
      }
      if (line[k] == '=' || line[k] == ':' || isBlank(line[k])) break;
      ++k;
    }
    const std::size_t key_end = std::min(k, line.size());
    std::size_t v = key_end;
    while (v < line.size() && isBlank(line[v])) ++v;
    if (v < line.size() && (line[v] == '=' || line[v] == ':')) ++v;
    while (v < line.size() && isBlank(line[v])) ++v;
    out[unescape(line, 0, key_end)] = unescape(line, v, line.size());
  }
  return out;
}

}  // namespace furniture_detail
}  // namespace pose_aware_depth
