// The baseline of bench/http_bench.sh: a bare cpp-httplib server that answers
// GET /api/v1/state with a fixed body (the bytes of a real mecanumd state,
// read from a file), on cpp-httplib's own accept loop (TCP_NODELAY, 16
// workers, SO_REUSEADDR). mecanumd processes requests with the same httplib
// code but reads and writes them through its own accept front
// (server/http/http_front.hpp, 4 workers); the gap between the two is the
// cost of mecanumd's handler (telemetry read, JSON serialisation, routing
// wrapper, access log and request counting) plus that of the front.
//
//   bare_httplib --body FILE [--port N]   (port 0 or absent: a free port)
// Prints "listening http=127.0.0.1:PORT" once bound.

#include <httplib.h>

#include <sys/socket.h>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

int main(int argc, char** argv) {
  std::string body_path;
  int port = 0;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string flag = argv[i];
    if (flag == "--body") body_path = argv[i + 1];
    else if (flag == "--port") port = std::stoi(argv[i + 1]);
  }
  std::ifstream in(body_path);
  if (body_path.empty() || !in) {
    std::fprintf(stderr, "usage: bare_httplib --body FILE [--port N]\n");
    return 2;
  }
  std::ostringstream content;
  content << in.rdbuf();
  const std::string body = content.str();

  httplib::Server server;
  server.new_task_queue = [] { return new httplib::ThreadPool(16); };
  server.set_tcp_nodelay(true);
  // The same keep-alive as mecanumd's server (server/http/http_server.cpp: 100 requests,
  // 5 s), not httplib's default of 5 requests per connection: otherwise the bare handler
  // pays a reconnect every fifth request and the ratio flatters mecanumd.
  server.set_keep_alive_max_count(100);
  server.set_keep_alive_timeout(5);
  server.set_socket_options([](socket_t sock) {
    int yes = 1;
    setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof(yes));
  });
  server.Get("/api/v1/state", [&body](const httplib::Request&, httplib::Response& res) { res.set_content(body, "application/json"); });
  const int bound = port == 0 ? server.bind_to_any_port("127.0.0.1") : (server.bind_to_port("127.0.0.1", port) ? port : -1);
  if (bound < 0) {
    std::fprintf(stderr, "bare_httplib: cannot bind 127.0.0.1:%d\n", port);
    return 1;
  }
  std::printf("listening http=127.0.0.1:%d body_bytes=%zu\n", bound, body.size());
  std::fflush(stdout);
  server.listen_after_bind();
  return 0;
}
