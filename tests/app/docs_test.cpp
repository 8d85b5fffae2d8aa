// The documentation's links: every relative link of README.md and docs/ names a file of the repository, and
// a link into a page's section (page.md#section) names one of its headings, so that a page moved or a
// heading renamed breaks this test, not a reader's click.
#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

const fs::path kRoot = DIAPHRAGM_SOURCE_DIR;

std::string read(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<fs::path> pages() {
  std::vector<fs::path> out{kRoot / "README.md"};
  for (const auto& e : fs::recursive_directory_iterator(kRoot / "docs"))
    if (e.is_regular_file() && e.path().extension() == ".md") out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

// GitHub's anchor of a heading: lower case, punctuation other than '-' and '_' dropped, spaces as '-'.
std::string anchor(const std::string& heading) {
  std::string a;
  for (unsigned char c : heading) {
    if (std::isalnum(c) || c == '-' || c == '_' || c >= 0x80)
      a += static_cast<char>(std::tolower(c));
    else if (c == ' ')
      a += '-';
  }
  return a;
}

std::set<std::string> anchors(const fs::path& page) {
  std::set<std::string> out;
  std::istringstream in(read(page));
  bool fenced = false;
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("```", 0) == 0) fenced = !fenced;
    if (fenced || line.empty() || line[0] != '#') continue;
    const auto text = line.find_first_not_of('#');
    if (text == std::string::npos) continue;
    out.insert(anchor(line.substr(line.find_first_not_of(' ', text))));
  }
  return out;
}

// Markdown links outside code: [text](target).
std::vector<std::string> links(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  bool fenced = false;
  static const std::regex link(R"(\]\(([^()\s]+)\))");
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("```", 0) == 0) fenced = !fenced;
    if (fenced) continue;
    // Inline code spans hold examples, not links.
    std::string plain;
    bool code = false;
    for (char c : line) {
      if (c == '`') code = !code;
      else if (!code) plain += c;
    }
    for (std::sregex_iterator it(plain.begin(), plain.end(), link), end; it != end; ++it) out.push_back((*it)[1]);
  }
  return out;
}

}  // namespace

TEST(Docs, EveryRelativeLinkResolves) {
  int checked = 0;
  for (const auto& page : pages()) {
    for (const auto& target : links(read(page))) {
      if (target.find("://") != std::string::npos || target.rfind("mailto:", 0) == 0) continue;
      const auto hash = target.find('#');
      const std::string file = target.substr(0, hash), section = hash == std::string::npos ? "" : target.substr(hash + 1);
      const fs::path dest = file.empty() ? page : (page.parent_path() / file).lexically_normal();
      ++checked;
      EXPECT_TRUE(fs::exists(dest)) << fs::relative(page, kRoot).string() << " links to " << target
                                    << ", which does not exist";
      if (!section.empty() && fs::exists(dest) && dest.extension() == ".md") {
        EXPECT_TRUE(anchors(dest).count(section)) << fs::relative(page, kRoot).string() << " links to " << target
                                                  << ": no heading of " << fs::relative(dest, kRoot).string()
                                                  << " has that anchor";
      }
    }
  }
  // The README alone links a dozen pages: a parser that found none would pass blind.
  EXPECT_GE(checked, 30);
}

TEST(Docs, TheAnchorOfAHeadingIsGithubs) {
  EXPECT_EQ(anchor("Static data"), "static-data");
  EXPECT_EQ(anchor("Geometry"), "geometry");
  EXPECT_EQ(anchor("Exit codes, and the error contract"), "exit-codes-and-the-error-contract");
}

TEST(Docs, TheReadmeStaysShort) {
  std::istringstream in(read(kRoot / "README.md"));
  int lines = 0;
  for (std::string line; std::getline(in, line);) ++lines;
  EXPECT_LE(lines, 220) << "README.md is the front door: reference pages belong in docs/";
}
