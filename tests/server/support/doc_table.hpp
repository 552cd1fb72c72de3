#pragma once
// Tables in the docs generated from a test's own data (the bad-input
// catalogues of docs/reliability.md): Markdown cells for arbitrary bytes, and
// a check that the doc holds exactly the table the test renders. With
// MECANUMD_UPDATE_DOCS=1 in the environment the check rewrites the doc
// instead (scripts/update-catalogue.sh runs that).

#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <string_view>

namespace mecanumd::server_test {

/// `text` as one Markdown table cell in a code span: bytes that are not
/// printable ASCII as \xNN, '|' escaped, long text shortened with its size.
inline std::string CodeCell(std::string_view text, std::size_t max_chars = 60) {
  std::string out;
  std::size_t shown = 0;
  for (; shown < text.size() && out.size() < max_chars; ++shown) {
    const auto c = static_cast<unsigned char>(text[shown]);
    if (c == '|') {
      out += "\\|";
    } else if (c == '`') {
      out += "\\x60";
    } else if (c == '\r') {
      out += "\\r";
    } else if (c == '\n') {
      out += "\\n";
    } else if (c < 0x20 || c >= 0x7F) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02X", c);
      out += buf;
    } else {
      out += static_cast<char>(c);
    }
  }
  if (shown < text.size()) out += "... (" + std::to_string(text.size()) + " bytes)";
  return out.empty() ? std::string() : "`" + out + "`";
}

/// Checks that `doc` (relative to the source tree) holds `table` between
/// "<!-- BEGIN GENERATED name -->" and "<!-- END GENERATED name -->".
inline void CheckGeneratedDocTable(const std::string& source_dir, const std::string& doc, const std::string& name,
                                   const std::string& table) {
  const std::string path = source_dir + "/" + doc;
  std::ifstream in(path);
  ASSERT_TRUE(in) << path;
  std::stringstream ss;
  ss << in.rdbuf();
  std::string text = ss.str();
  const std::string begin = "<!-- BEGIN GENERATED " + name + " -->\n";
  const std::string end = "<!-- END GENERATED " + name + " -->";
  const std::size_t b = text.find(begin);
  const std::size_t e = text.find(end);
  ASSERT_NE(b, std::string::npos) << path << " has no \"" << begin << "\"";
  ASSERT_NE(e, std::string::npos) << path << " has no \"" << end << "\"";
  ASSERT_LT(b, e);
  const std::size_t from = b + begin.size();
  const std::string current = text.substr(from, e - from);
  if (current == table) return;
  if (const char* update = std::getenv("MECANUMD_UPDATE_DOCS"); update != nullptr && std::string(update) == "1") {
    text.replace(from, e - from, table);
    std::ofstream(path) << text;
    std::printf("updated %s (%s)\n", path.c_str(), name.c_str());
    return;
  }
  ADD_FAILURE() << doc << ": the generated table \"" << name
                << "\" is out of date; run scripts/update-catalogue.sh (or this test with MECANUMD_UPDATE_DOCS=1).\n"
                << "expected:\n" << table;
}

}  // namespace mecanumd::server_test
