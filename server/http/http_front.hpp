#pragma once
// The accept front of the REST server. One epoll thread owns the listening
// socket and every connection: it reads each request head and body, with
// limits and a deadline (HeadScanner), into memory, and only a complete
// request becomes a job for the small worker pool, which runs cpp-httplib's
// own request processing (routing, handlers, error/exception/logger
// handlers) on those bytes. The reply goes back to the epoll thread, which
// writes it with a deadline. So no worker ever waits on the network, and slow
// or huge requests cannot hold workers or memory.
//
// Why not cpp-httplib's own accept loop: Debian's 0.11.4 holds one worker
// thread per connection while it reads the head (40 slow clients delayed an
// e-stop by 5 s), buffers unbounded header lines (CVE-2025-53628) and whole
// chunked bodies (CVE-2025-46728).

#include "server/http/head_scanner.hpp"
#include "server/http/http_metrics.hpp"

#include <httplib.h>

#include <chrono>
#include <cstddef>
#include <memory>
#include <string>
#include <string_view>

namespace mecanumd::server {

/// cpp-httplib's request processing, without its sockets: Process runs one
/// complete request held in memory through the handlers registered on this
/// server and returns the reply's bytes. Any thread, concurrently.
class ProcessingServer : public httplib::Server {
 public:
  struct Peer {
    std::string remote_ip;
    int remote_port{0};
    std::string local_ip;
    int local_port{0};
    int fd{-1};  ///< the connection's socket; handlers never touch it
  };
  struct Reply {
    std::string bytes;
    bool close{false};  ///< the connection must close after this reply
  };

  /// `request` is one head and its Content-Length body, nothing more.
  /// `close_connection`: the reply says Connection: close. `continue_sent`:
  /// the front already answered Expect: 100-continue, so httplib's own
  /// "100 Continue" is dropped.
  Reply Process(std::string_view request, const Peer& peer, bool close_connection, bool continue_sent);
};

struct HttpFrontOptions {
  std::string bind{"127.0.0.1"};
  int port{8080};  ///< 0: any free port (see HttpFront::port)
  HeadLimits limits{};
  /// A whole request (head and body) must arrive within this of the
  /// connection being ready for it (accepted, or the previous reply written);
  /// with no byte of it by then, an idle keep-alive connection just closes.
  std::chrono::milliseconds request_timeout{5000};
  std::chrono::milliseconds write_timeout{5000};  ///< a reply must be taken by the client within this
  /// After a final reply the socket is half-closed and unread input drained
  /// for up to this long, so the reply is not destroyed by a TCP reset.
  std::chrono::milliseconds linger{2000};
  /// Connections open at once. At the cap a new connection evicts the one
  /// that has waited longest for its request (never one being served).
  std::size_t max_connections{256};
  std::size_t max_requests_per_connection{100};
  std::size_t workers{4};
};

class HttpFront {
 public:
  /// `server` and `counters` must outlive the front.
  HttpFront(HttpFrontOptions options, ProcessingServer& server, HttpEdgeCounters& counters);
  ~HttpFront();
  HttpFront(const HttpFront&) = delete;
  HttpFront& operator=(const HttpFront&) = delete;

  /// Binds and listens (SO_REUSEADDR, never SO_REUSEPORT). False if it cannot.
  [[nodiscard]] bool Bind();
  /// The bound port, after Bind; -1 before.
  [[nodiscard]] int port() const;
  /// Serves on the calling thread until Stop(); starts and joins the workers.
  void Run();
  /// Makes Run return (replies being written get up to 1 s); any thread, any time.
  void Stop();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace mecanumd::server
