// The dashboard's static files: served from web_root, never from outside it.

#include "tests/server/support/mecanumd_process.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <tuple>
#include <vector>

namespace mecanumd::server_test {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

class StaticFiles : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    const fs::path dir = MakeTempDir();
    root_ = dir / "web";
    fs::create_directories(root_ / "js");
    std::ofstream(root_ / "index.html") << "<html>dashboard</html>";
    std::ofstream(root_ / "js" / "app.js") << "console.log('hi');";
    // The dashboard's packages are served from web/node_modules, a few levels down.
    fs::create_directories(root_ / "node_modules" / "uplot" / "dist");
    std::ofstream(root_ / "node_modules" / "uplot" / "dist" / "uPlot.esm.js") << "export default 1;";
    std::ofstream(root_ / "node_modules" / "uplot" / "dist" / "uPlot.min.css") << ".uplot{}";
    std::ofstream(root_ / "js" / "mod.mjs") << "export const x = 1;";
    std::ofstream(dir / "secret.txt") << "outside the web root";
    fs::create_symlink(dir / "secret.txt", root_ / "leak.txt");  // symlink escaping the root
    fs::create_symlink("/etc", root_ / "etc");                    // directory symlink escaping the root
    json config = DefaultConfig();
    config["server"] = {{"web_root", root_.string()}};
    server_ = new MecanumdProcess(ProcessOptions().WithConfig(config));
  }
  static void TearDownTestSuite() {
    delete server_;
    server_ = nullptr;
  }
  static inline fs::path root_;
  static inline MecanumdProcess* server_ = nullptr;
};

TEST_F(StaticFiles, RootServesIndexHtml) {
  httplib::Client client = server_->Client();
  const auto r = client.Get("/");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200);
  EXPECT_EQ(r->body, "<html>dashboard</html>");
  EXPECT_EQ(r->get_header_value("Content-Type"), "text/html; charset=utf-8");
}

TEST_F(StaticFiles, FilesInSubdirectoriesGetTheirContentType) {
  httplib::Client client = server_->Client();
  const auto r = client.Get("/js/app.js");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200);
  EXPECT_EQ(r->get_header_value("Content-Type"), "text/javascript; charset=utf-8");
}

TEST_F(StaticFiles, ModulesAndStylesheetsDeepInTheTreeGetTheTypesBrowsersRequire) {
  // A browser refuses an ES module served with a non-JavaScript type, and a
  // stylesheet that is not text/css.
  httplib::Client client = server_->Client();
  for (const auto& [path, type, body] : std::vector<std::tuple<std::string, std::string, std::string>>{
           {"/node_modules/uplot/dist/uPlot.esm.js", "text/javascript; charset=utf-8", "export default 1;"},
           {"/node_modules/uplot/dist/uPlot.min.css", "text/css; charset=utf-8", ".uplot{}"},
           {"/js/mod.mjs", "text/javascript; charset=utf-8", "export const x = 1;"}}) {
    const auto r = client.Get(path);
    ASSERT_TRUE(r) << path;
    EXPECT_EQ(r->status, 200) << path;
    EXPECT_EQ(r->get_header_value("Content-Type"), type) << path;
    EXPECT_EQ(r->body, body) << path;
  }
}

TEST_F(StaticFiles, NothingOutsideTheRootIsServed) {
  const int port = server_->port();
  for (const std::string target :
       {"/../secret.txt", "/js/../../secret.txt", "/%2e%2e/secret.txt", "/%2E%2E%2Fsecret.txt", "/leak.txt", "/etc/passwd", "/etc/hostname",
        "/..%2f..%2f..%2fetc%2fpasswd", "//etc/passwd"}) {
    // Raw requests: an HTTP client library might normalise the dots away.
    const std::string reply = RawExchange(port, "GET " + target + " HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n", std::chrono::milliseconds(1000));
    EXPECT_EQ(reply.rfind("HTTP/1.1 404", 0), 0u) << target << "\n" << reply;
    EXPECT_EQ(reply.find("outside the web root"), std::string::npos) << target;
    EXPECT_EQ(reply.find("root:"), std::string::npos) << target;
    EXPECT_NE(reply.find("\"not_found\""), std::string::npos) << target;
  }
}

TEST_F(StaticFiles, MissingFileIsAJson404) {
  httplib::Client client = server_->Client();
  const auto r = Get(client, "/nope.html");
  EXPECT_EQ(r.status, 404);
  EXPECT_EQ(r.body["error"]["code"], "not_found");
}

TEST_F(StaticFiles, WritesToStaticPathsAre404NotMethodErrors) {
  httplib::Client client = server_->Client();
  const auto r = Send(client, "POST", "/index.html", "{}");
  EXPECT_EQ(r.status, 404);
  EXPECT_EQ(r.body["error"]["code"], "not_found");
}

}  // namespace
}  // namespace mecanumd::server_test
