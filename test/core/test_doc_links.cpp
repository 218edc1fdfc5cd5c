// Every relative link of README.md and docs/ (Markdown `[text](target)` and `![alt](target)`) points at
// a file that exists, and every anchor (`#heading`) at a heading that exists in that file, with the
// heading ids GitHub gives them. Links to the web are not followed (the machines are offline).
#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

const fs::path kSource = fs::weakly_canonical(PADEPTH_SOURCE_DIR);

std::vector<std::string> linesOf(const fs::path& p) {
  std::ifstream in(p);
  std::vector<std::string> out;
  std::string line;
  while (std::getline(in, line)) out.push_back(line);
  return out;
}

// U+2000..U+2BFF (dashes, quotes, arrows, mathematical and technical symbols) is punctuation and
// symbols to GitHub, which drops it from heading ids; its super- and subscripts (U+2070..U+209F) and
// letterlike symbols (U+2100..U+214F) are kept. Those code points are the three-byte UTF-8 sequences
// E2 80 80 .. E2 AF BF.
bool droppedSymbol(const std::string& s, std::size_t i) {
  if (i + 2 >= s.size() || static_cast<unsigned char>(s[i]) != 0xE2) return false;
  const unsigned cp = 0x2000u + ((static_cast<unsigned char>(s[i + 1]) & 0x3Fu) << 6) +
                      (static_cast<unsigned char>(s[i + 2]) & 0x3Fu);
  if (cp < 0x2000u || cp > 0x2BFFu) return false;
  return !(cp >= 0x2070u && cp <= 0x209Fu) && !(cp >= 0x2100u && cp <= 0x214Fu);
}

// GitHub's heading id: lower case; letters, digits, '-', '_' and spaces kept (bytes of UTF-8 letters
// too), every space becomes '-', everything else is dropped; inline code ticks and link syntax go.
std::string headingId(std::string text) {
  // [label](target) -> label
  text = std::regex_replace(text, std::regex(R"(\[([^\]]*)\]\([^)]*\))"), "$1");
  std::string id;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(text[i]);
    if (droppedSymbol(text, i)) i += 2;
    else if (c >= 0x80) id += static_cast<char>(c);
    else if (std::isalnum(c)) id += static_cast<char>(std::tolower(c));
    else if (c == '-' || c == '_') id += static_cast<char>(c);
    else if (c == ' ') id += '-';
  }
  return id;
}

struct MarkdownFile {
  std::set<std::string> anchors;
  std::vector<std::pair<int, std::string>> links;  // line number, target
};

MarkdownFile parse(const fs::path& p) {
  static const std::regex kHeading(R"(^\s{0,3}(#{1,6})\s+(.*?)\s*#*\s*$)");
  static const std::regex kLink(R"re(!?\[[^\]]*\]\(\s*<?([^)\s>]+)>?(?:\s+"[^"]*")?\s*\))re");
  static const std::regex kHtmlAnchor(R"re(<a\s+(?:name|id)="([^"]+)")re");
  MarkdownFile f;
  std::map<std::string, int> seen;
  bool fenced = false;
  int n = 0;
  for (const std::string& raw : linesOf(p)) {
    ++n;
    const auto first = raw.find_first_not_of(' ');
    if (first != std::string::npos && raw.compare(first, 3, "```") == 0) {
      fenced = !fenced;
      continue;
    }
    if (fenced) continue;
    // Inline code spans are not links.
    const std::string line = std::regex_replace(raw, std::regex("`[^`]*`"), "");
    std::smatch m;
    if (std::regex_match(raw, m, kHeading)) {
      const std::string id = headingId(m[2]);
      const int k = seen[id]++;
      f.anchors.insert(k == 0 ? id : id + "-" + std::to_string(k));
    }
    for (std::sregex_iterator it(line.begin(), line.end(), kHtmlAnchor), end; it != end; ++it)
      f.anchors.insert((*it)[1]);
    for (std::sregex_iterator it(line.begin(), line.end(), kLink), end; it != end; ++it)
      f.links.emplace_back(n, (*it)[1]);
  }
  return f;
}

std::vector<fs::path> markdownFiles() {
  std::vector<fs::path> out{kSource / "README.md"};  // kSource is canonical: paths compare as strings
  for (const auto& e : fs::recursive_directory_iterator(kSource / "docs"))
    if (e.is_regular_file() && e.path().extension() == ".md") out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

bool external(const std::string& target) {
  return target.rfind("http://", 0) == 0 || target.rfind("https://", 0) == 0 ||
         target.rfind("mailto:", 0) == 0;
}

}  // namespace

TEST(DocLinks, EveryRelativeLinkAndAnchorResolves) {
  std::map<fs::path, MarkdownFile> parsed;
  auto get = [&](const fs::path& p) -> const MarkdownFile& {
    auto it = parsed.find(p);
    if (it == parsed.end()) it = parsed.emplace(p, parse(p)).first;
    return it->second;
  };
  int checked = 0;
  for (const fs::path& md : markdownFiles()) {
    for (const auto& [line, target] : get(md).links) {
      if (external(target)) continue;
      ++checked;
      const auto hash = target.find('#');
      const std::string path_part = target.substr(0, hash);
      const std::string anchor = hash == std::string::npos ? "" : target.substr(hash + 1);
      const fs::path resolved =
          path_part.empty() ? md : fs::weakly_canonical(md.parent_path() / path_part);
      const std::string where = fs::relative(md, kSource).string() + ":" + std::to_string(line);
      if (!fs::exists(resolved)) {
        ADD_FAILURE() << where << " links to " << target << ", which does not exist";
        continue;
      }
      if (resolved.string().rfind(kSource.string(), 0) != 0)
        ADD_FAILURE() << where << " links to " << target << ", outside the repository";
      if (!anchor.empty() && resolved.extension() == ".md")
        EXPECT_TRUE(get(resolved).anchors.count(anchor))
            << where << " links to " << target << ": " << fs::relative(resolved, kSource).string()
            << " has no heading with the id '" << anchor << "'";
    }
  }
  EXPECT_GT(checked, 30) << "read too few links: is the link pattern still right?";
}

TEST(DocLinks, EveryDocsPageIsReachableFromTheFrontPage) {
  // Breadth-first over relative links from README.md; every docs/*.md page must be reached.
  std::set<fs::path> reached;
  std::vector<fs::path> queue{kSource / "README.md"};
  while (!queue.empty()) {
    const fs::path p = queue.back();
    queue.pop_back();
    if (!reached.insert(p).second) continue;
    for (const auto& [line, target] : parse(p).links) {
      if (external(target)) continue;
      const std::string path_part = target.substr(0, target.find('#'));
      if (path_part.empty()) continue;
      const fs::path next = fs::weakly_canonical(p.parent_path() / path_part);
      if (next.extension() == ".md" && fs::exists(next)) queue.push_back(next);
    }
  }
  for (const fs::path& md : markdownFiles())
    EXPECT_TRUE(reached.count(md)) << fs::relative(md, kSource).string()
                                   << " cannot be reached by links from README.md";
}

TEST(DocLinks, HeadingIdsFollowGitHub) {
  EXPECT_EQ(headingId("Your robot's data"), "your-robots-data");
  EXPECT_EQ(headingId("Does it work? The paper reproduction"), "does-it-work-the-paper-reproduction");
  EXPECT_EQ(headingId("`padepth eval --align floor`"), "padepth-eval---align-floor");
  EXPECT_EQ(headingId("Nodes: DepthNodelet / synthetic_camera"), "nodes-depthnodelet--synthetic_camera");
  // Dashes and arrows are dropped, letters beyond ASCII kept.
  EXPECT_EQ(headingId("Tables 1\u2013" "3 \u2014 smoke run"), "tables-13--smoke-run");
  EXPECT_EQ(headingId("odom \u2192 camera"), "odom--camera");
  EXPECT_EQ(headingId("pitch \u03c0/2"), "pitch-\u03c02");
}
