// The dashboard's files under web_root, served at / (index.html). A request
// can never read outside web_root: ".." segments are refused, and the file's
// canonical path (symlinks resolved) must lie inside the canonical root.

#include "server/http/routes.hpp"
#include "server/request_json.hpp"

#include <spdlog/spdlog.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

namespace mecanumd::server {

namespace fs = std::filesystem;

namespace {

// The dashboard is a handful of small files; anything larger is not ours to serve.
constexpr std::uintmax_t kMaxStaticFileBytes = 16U * 1024U * 1024U;

std::string ContentType(const fs::path& file) {
  static const std::map<std::string, std::string> kTypes{
      {".html", "text/html; charset=utf-8"}, {".htm", "text/html; charset=utf-8"}, {".js", "text/javascript; charset=utf-8"},
      {".mjs", "text/javascript; charset=utf-8"}, {".css", "text/css; charset=utf-8"}, {".json", "application/json"},
      {".svg", "image/svg+xml"}, {".png", "image/png"}, {".ico", "image/x-icon"}, {".txt", "text/plain; charset=utf-8"},
      {".map", "application/json"}, {".woff2", "font/woff2"}, {".wasm", "application/wasm"}};
  const auto it = kTypes.find(file.extension().string());
  return it == kTypes.end() ? "application/octet-stream" : it->second;
}

ApiError NotFound(const std::string& path) { return MakeError(404, "not_found", "No file at " + path + "."); }

// The file under `root` that `request_path` names, or nullopt if it does not
// exist or would escape the root.
std::optional<fs::path> Resolve(const fs::path& root, const std::string& request_path) {
  if (root.empty() || request_path.find('\0') != std::string::npos) return std::nullopt;
  const fs::path relative = fs::path(request_path).relative_path();
  for (const auto& part : relative) {
    if (part == "..") return std::nullopt;
  }
  std::error_code ec;
  fs::path file = fs::canonical(root / relative, ec);
  if (ec) return std::nullopt;
  if (fs::is_directory(file, ec)) file = fs::canonical(file / "index.html", ec);
  if (ec || !fs::is_regular_file(file, ec)) return std::nullopt;
  // Inside the root: the root is a prefix of the path component by component.
  auto [root_end, file_it] = std::mismatch(root.begin(), root.end(), file.begin(), file.end());
  if (root_end != root.end()) return std::nullopt;
  return file;
}

}  // namespace

void RegisterStaticFiles(Router& router, const RouteContext& ctx) {
  std::error_code ec;
  fs::path root = fs::canonical(ctx.options.web_root, ec);
  if (ec || !fs::is_directory(root, ec)) {
    spdlog::warn("web_root \"{}\" is not a directory; the dashboard will not be served", ctx.options.web_root);
    root.clear();
  }
  // Everything outside /api/ (those answer JSON 404s of their own).
  router.Fallback(R"(/(?!api/).*)", [root](const HttpRequest& req, httplib::Response& res) {
    const auto file = Resolve(root, req.raw.path);
    std::error_code size_ec;
    if (!file || fs::file_size(*file, size_ec) > kMaxStaticFileBytes || size_ec) {
      ReplyError(res, NotFound(req.raw.path));
      return;
    }
    std::ifstream in(*file, std::ios::binary);
    std::ostringstream content;
    content << in.rdbuf();
    if (!in) {
      ReplyError(res, NotFound(req.raw.path));
      return;
    }
    res.status = 200;
    res.set_content(content.str(), ContentType(*file).c_str());
  });
}

}  // namespace mecanumd::server
