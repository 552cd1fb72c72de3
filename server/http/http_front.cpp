// Eigen (via request_json.hpp) before httplib.h: httplib includes <resolv.h>,
// whose `#define _res` breaks Eigen's headers.
#include "server/request_json.hpp"

#include "server/http/http_front.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cerrno>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <mutex>
#include <thread>
#include <unordered_map>
#include <vector>

#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <pthread.h>
#include <sys/epoll.h>
#include <sys/eventfd.h>
#include <sys/select.h>
#include <sys/socket.h>
#include <unistd.h>

namespace mecanumd::server {

namespace {

using Clock = std::chrono::steady_clock;

constexpr std::string_view kContinue = "HTTP/1.1 100 Continue\r\n\r\n";
constexpr std::uint64_t kListenerId = 0;
constexpr std::uint64_t kWakeId = 1;
constexpr std::size_t kReadChunk = 16 * 1024;
// Reads per connection and wake-up, so one fast sender cannot starve the rest.
constexpr int kReadsPerWakeup = 4;
constexpr std::size_t kLingerBytesPerWakeup = 256 * 1024;
constexpr std::chrono::milliseconds kStopGrace{1000};

// One request in memory as an httplib::Stream: reads come from the buffered
// bytes, writes are collected for the epoll thread to send.
class MemoryStream final : public httplib::Stream {
 public:
  MemoryStream(std::string_view input, const ProcessingServer::Peer& peer, bool drop_continue)
      : input_(input), peer_(peer), drop_continue_(drop_continue) {}

  bool is_readable() const override { return pos_ < input_.size(); }
  bool is_writable() const override { return true; }
  ssize_t read(char* ptr, size_t size) override {
    const std::size_t n = std::min(size, input_.size() - pos_);
    std::memcpy(ptr, input_.data() + pos_, n);
    pos_ += n;
    return static_cast<ssize_t>(n);
  }
  ssize_t write(const char* ptr, size_t size) override {
    // httplib answers Expect: 100-continue itself; the front already did,
    // before it read the body httplib now gets from memory.
    if (drop_continue_ && output_.empty() && std::string_view(ptr, size) == kContinue) {
      drop_continue_ = false;
      return static_cast<ssize_t>(size);
    }
    output_.append(ptr, size);
    return static_cast<ssize_t>(size);
  }
  void get_remote_ip_and_port(std::string& ip, int& port) const override {
    ip = peer_.remote_ip;
    port = peer_.remote_port;
  }
  void get_local_ip_and_port(std::string& ip, int& port) const override {
    ip = peer_.local_ip;
    port = peer_.local_port;
  }
  // Built without CPPHTTPLIB_USE_POLL, process_request answers 500 for an fd
  // select() cannot watch; nothing here selects on it, so hide such fds.
  socket_t socket() const override { return peer_.fd >= 0 && peer_.fd < FD_SETSIZE ? peer_.fd : -1; }

  std::string TakeOutput() { return std::move(output_); }

 private:
  std::string_view input_;
  std::size_t pos_{0};
  const ProcessingServer::Peer& peer_;
  bool drop_continue_;
  std::string output_;
};

const char* ReasonPhrase(int status) {
  switch (status) {
    case 400: return "Bad Request";
    case 408: return "Request Timeout";
    case 411: return "Length Required";
    case 413: return "Payload Too Large";
    case 414: return "URI Too Long";
    case 431: return "Request Header Fields Too Large";
    case 500: return "Internal Server Error";
    case 503: return "Service Unavailable";
    default: return "Error";
  }
}

// A reply the front makes itself: the API's error shape, and the connection closes after it.
std::string ErrorReply(const ApiError& error) {
  const std::string body = error.ToJson().dump();
  return fmt::format("HTTP/1.1 {} {}\r\nContent-Type: application/json\r\nContent-Length: {}\r\nConnection: close\r\n\r\n{}",
                     error.status, ReasonPhrase(error.status), body.size(), body);
}

void AddressOf(const sockaddr_storage& addr, socklen_t len, std::string& ip, int& port) {
  std::array<char, NI_MAXHOST> host{};
  std::array<char, NI_MAXSERV> serv{};
  if (getnameinfo(reinterpret_cast<const sockaddr*>(&addr), len, host.data(), host.size(), serv.data(), serv.size(),
                  NI_NUMERICHOST | NI_NUMERICSERV) == 0) {
    ip = host.data();
    port = std::atoi(serv.data());
  }
}

}  // namespace

ProcessingServer::Reply ProcessingServer::Process(std::string_view request, const Peer& peer, bool close_connection,
                                                  bool continue_sent) {
  MemoryStream stream(request, peer, continue_sent);
  bool connection_closed = false;
  bool ok = false;
  try {
    ok = process_request(stream, close_connection, connection_closed, nullptr);
  } catch (const std::exception& e) {
    // Handler exceptions are answered by the exception handler inside
    // process_request; this is only httplib itself failing (bad_alloc, ...).
    spdlog::error("http: request processing failed: {}", e.what());
  }
  Reply reply;
  reply.bytes = stream.TakeOutput();
  if (!ok && reply.bytes.empty()) {
    reply.bytes = ErrorReply(MakeError(500, "internal_error", "The server failed to handle the request; see its log."));
  }
  reply.close = close_connection || connection_closed || !ok;
  return reply;
}

struct HttpFront::Impl {
  enum class State {
    kReading,     // waiting for (the rest of) a request
    kProcessing,  // the request is with a worker; not read from
    kWriting,     // sending a reply
    kLingering,   // final reply sent, write side shut; draining input until the peer closes
  };

  struct Conn {
    std::uint64_t id{0};
    int fd{-1};
    State state{State::kReading};
    bool dead{false};
    std::string in;             // received, not yet taken as a request
    std::string out;            // to send
    std::size_t out_sent{0};
    HeadScanner scanner;
    Clock::time_point ready;     // when it became ready for the current request
    Clock::time_point deadline;  // of the current state (none while processing)
    bool continue_sent{false};
    bool close_after_write{false};
    bool peer_eof{false};
    std::size_t served{0};
    std::uint32_t events{0};
    ProcessingServer::Peer peer;
  };

  struct Job {
    std::uint64_t id{0};
    std::string request;
    ProcessingServer::Peer peer;
    bool close{false};
    bool continue_sent{false};
  };

  struct Done {
    std::uint64_t id{0};
    ProcessingServer::Reply reply;
  };

  Impl(HttpFrontOptions options_in, ProcessingServer& server_in, HttpEdgeCounters& counters_in)
      : options(std::move(options_in)), server(server_in), counters(counters_in) {
    wake_fd = eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
  }
  ~Impl() {
    for (int fd : {listen_fd, epoll_fd, wake_fd, spare_fd}) {
      if (fd >= 0) close(fd);
    }
  }

  bool Bind();
  void Run();
  void Wake() const {
    const std::uint64_t one = 1;
    if (wake_fd >= 0) (void)!write(wake_fd, &one, sizeof(one));
  }

  // Epoll thread only, from here on.
  void Accept();
  bool MakeRoom();
  void OnEvent(Conn& c, std::uint32_t events);
  void OnReadable(Conn& c);
  void Advance(Conn& c);
  void Dispatch(Conn& c, std::size_t bytes);
  void Refuse(Conn& c, HeadVerdict verdict, const std::string& message);
  void SendFinal(Conn& c, const ApiError& error);
  void OnDone(Done& d);
  bool Flush(Conn& c);
  void AfterWrite(Conn& c);
  void Linger(Conn& c);
  void Drain(Conn& c);
  void Close(Conn& c);
  void SetInterest(Conn& c);
  int CheckDeadlines(Clock::time_point now);
  void BeginStop();
  void WorkerLoop();

  HttpFrontOptions options;
  ProcessingServer& server;
  HttpEdgeCounters& counters;
  int listen_fd{-1};
  int epoll_fd{-1};
  int wake_fd{-1};
  int spare_fd{-1};  // given up to accept-and-close when out of descriptors
  int port{-1};
  std::atomic<bool> stop_requested{false};
  bool stopping{false};
  Clock::time_point stop_deadline;

  std::unordered_map<std::uint64_t, std::unique_ptr<Conn>> conns;
  std::vector<std::uint64_t> graveyard;  // closed this iteration, erased at its end
  std::size_t live{0};
  std::uint64_t next_id{2};
  std::array<char, kReadChunk> read_buf{};

  std::mutex jobs_mutex;
  std::condition_variable jobs_cv;
  std::deque<Job> urgent_jobs;  // e-stop and stop: ahead of everything else
  std::deque<Job> jobs;
  bool workers_exit{false};

  std::mutex done_mutex;
  std::vector<Done> done;
};

bool HttpFront::Impl::Bind() {
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  hints.ai_flags = AI_PASSIVE;
  addrinfo* result = nullptr;
  const std::string port_text = std::to_string(options.port);
  if (getaddrinfo(options.bind.c_str(), port_text.c_str(), &hints, &result) != 0) return false;
  for (addrinfo* rp = result; rp != nullptr && listen_fd < 0; rp = rp->ai_next) {
    const int fd = socket(rp->ai_family, rp->ai_socktype | SOCK_NONBLOCK | SOCK_CLOEXEC, rp->ai_protocol);
    if (fd < 0) continue;
    // SO_REUSEADDR for a quick restart, never SO_REUSEPORT: that would let a
    // second mecanumd bind the same port and take half the commands.
    int yes = 1;
    setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof(yes));
    if (rp->ai_family == AF_INET6) {
      int no = 0;  // "::" also serves IPv4, as cpp-httplib's own bind did
      setsockopt(fd, IPPROTO_IPV6, IPV6_V6ONLY, &no, sizeof(no));
    }
    if (bind(fd, rp->ai_addr, rp->ai_addrlen) == 0 && listen(fd, SOMAXCONN) == 0) {
      listen_fd = fd;
    } else {
      close(fd);
    }
  }
  freeaddrinfo(result);
  if (listen_fd < 0) return false;

  sockaddr_storage addr{};
  socklen_t len = sizeof(addr);
  std::string ip;
  getsockname(listen_fd, reinterpret_cast<sockaddr*>(&addr), &len);
  AddressOf(addr, len, ip, port);

  epoll_fd = epoll_create1(EPOLL_CLOEXEC);
  spare_fd = open("/dev/null", O_RDONLY | O_CLOEXEC);
  if (epoll_fd < 0 || wake_fd < 0) return false;
  epoll_event ev{};
  ev.events = EPOLLIN;
  ev.data.u64 = kListenerId;
  epoll_ctl(epoll_fd, EPOLL_CTL_ADD, listen_fd, &ev);
  ev.data.u64 = kWakeId;
  epoll_ctl(epoll_fd, EPOLL_CTL_ADD, wake_fd, &ev);
  return true;
}

void HttpFront::Impl::Run() {
  if (listen_fd < 0 || epoll_fd < 0) return;
  pthread_setname_np(pthread_self(), "http-front");
  std::vector<std::thread> workers;
  for (std::size_t i = 0; i < std::max<std::size_t>(1, options.workers); ++i) {
    workers.emplace_back([this] {
      pthread_setname_np(pthread_self(), "http-worker");
      WorkerLoop();
    });
  }

  std::array<epoll_event, 64> events{};
  int timeout_ms = 0;
  while (true) {
    if (stop_requested.load() && !stopping) BeginStop();
    if (stopping && (live == 0 || Clock::now() >= stop_deadline)) break;
    const int n = epoll_wait(epoll_fd, events.data(), static_cast<int>(events.size()), timeout_ms);
    for (int i = 0; i < n; ++i) {
      const std::uint64_t id = events[static_cast<std::size_t>(i)].data.u64;
      if (id == kListenerId) {
        if (!stopping) Accept();
      } else if (id == kWakeId) {
        std::uint64_t count = 0;
        (void)!read(wake_fd, &count, sizeof(count));
      } else if (auto it = conns.find(id); it != conns.end() && !it->second->dead) {
        OnEvent(*it->second, events[static_cast<std::size_t>(i)].events);
      }
    }
    std::vector<Done> finished;
    {
      std::lock_guard lock(done_mutex);
      finished.swap(done);
    }
    for (Done& d : finished) OnDone(d);
    timeout_ms = CheckDeadlines(Clock::now());
    for (std::uint64_t id : graveyard) conns.erase(id);
    graveyard.clear();
  }

  for (auto& [id, c] : conns) {
    if (!c->dead) Close(*c);
  }
  conns.clear();
  {
    std::lock_guard lock(jobs_mutex);
    workers_exit = true;
    urgent_jobs.clear();
    jobs.clear();
  }
  jobs_cv.notify_all();
  for (auto& t : workers) t.join();
  std::lock_guard lock(done_mutex);
  done.clear();
}

void HttpFront::Impl::BeginStop() {
  stopping = true;
  stop_deadline = Clock::now() + kStopGrace;
  if (listen_fd >= 0) {
    epoll_ctl(epoll_fd, EPOLL_CTL_DEL, listen_fd, nullptr);
    close(listen_fd);
    listen_fd = -1;
  }
  // Requests being served get their reply (then the connection closes); the rest close now.
  for (auto& [id, c] : conns) {
    if (c->dead) continue;
    if (c->state == State::kProcessing || c->state == State::kWriting) {
      c->close_after_write = true;
    } else {
      Close(*c);
    }
  }
}

void HttpFront::Impl::WorkerLoop() {
  while (true) {
    Job job;
    {
      std::unique_lock lock(jobs_mutex);
      jobs_cv.wait(lock, [this] { return workers_exit || !urgent_jobs.empty() || !jobs.empty(); });
      if (workers_exit) return;
      std::deque<Job>& queue = urgent_jobs.empty() ? jobs : urgent_jobs;
      job = std::move(queue.front());
      queue.pop_front();
    }
    const std::size_t head_end = job.request.find("\r\n\r\n");
    if (head_end != std::string::npos) OfferGzipOnly(job.request, head_end + 4);
    Done d{job.id, server.Process(job.request, job.peer, job.close, job.continue_sent)};
    {
      std::lock_guard lock(done_mutex);
      done.push_back(std::move(d));
    }
    Wake();
  }
}

void HttpFront::Impl::Accept() {
  while (true) {
    sockaddr_storage addr{};
    socklen_t len = sizeof(addr);
    const int fd = accept4(listen_fd, reinterpret_cast<sockaddr*>(&addr), &len, SOCK_NONBLOCK | SOCK_CLOEXEC);
    if (fd < 0) {
      if (errno == EINTR || errno == ECONNABORTED) continue;
      if ((errno == EMFILE || errno == ENFILE) && spare_fd >= 0) {
        // Out of descriptors: the pending connection would keep the listener
        // readable forever. Accept it with the spare descriptor and close it.
        close(spare_fd);
        const int dropped = accept(listen_fd, nullptr, nullptr);
        if (dropped >= 0) close(dropped);
        spare_fd = open("/dev/null", O_RDONLY | O_CLOEXEC);
        counters.Refused(EdgeRefusal::kFdLimit);
        spdlog::warn("http: out of file descriptors; a connection was closed unanswered");
      }
      return;  // EAGAIN, or nothing more to do now
    }
    if (live >= options.max_connections && !MakeRoom()) {
      const std::string busy = ErrorReply(MakeError(503, "server_busy",
                                                    "All " + std::to_string(options.max_connections) +
                                                        " connections are serving requests; retry shortly."));
      (void)!send(fd, busy.data(), busy.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
      close(fd);
      counters.Refused(EdgeRefusal::kCapacity);
      continue;
    }
    int yes = 1;
    // Without TCP_NODELAY every small reply waits for the peer's delayed ACK (~40 ms).
    setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &yes, sizeof(yes));
    auto c = std::make_unique<Conn>();
    c->id = next_id++;
    c->fd = fd;
    c->scanner = HeadScanner(options.limits);
    c->ready = Clock::now();
    c->deadline = c->ready + options.request_timeout;
    c->peer.fd = fd;
    AddressOf(addr, len, c->peer.remote_ip, c->peer.remote_port);
    sockaddr_storage local{};
    socklen_t local_len = sizeof(local);
    if (getsockname(fd, reinterpret_cast<sockaddr*>(&local), &local_len) == 0) {
      AddressOf(local, local_len, c->peer.local_ip, c->peer.local_port);
    }
    epoll_event ev{};
    ev.events = EPOLLIN;
    ev.data.u64 = c->id;
    if (epoll_ctl(epoll_fd, EPOLL_CTL_ADD, fd, &ev) != 0) {
      close(fd);
      continue;
    }
    c->events = EPOLLIN;
    ++live;
    counters.Opened();
    conns.emplace(c->id, std::move(c));
  }
}

// At the connection cap: drop a finished connection still draining, else the
// one that has waited longest for its request. Never one being served.
bool HttpFront::Impl::MakeRoom() {
  Conn* victim = nullptr;
  for (auto& [id, c] : conns) {
    if (c->dead) continue;
    if (c->state == State::kLingering) {
      if (victim == nullptr || victim->state != State::kLingering || c->ready < victim->ready) victim = c.get();
    } else if (c->state == State::kReading) {
      if (victim == nullptr || (victim->state != State::kLingering && c->ready < victim->ready)) victim = c.get();
    }
  }
  if (victim == nullptr) return false;
  if (victim->state == State::kReading) {
    counters.Evicted();
    spdlog::debug("http: connection from {}:{} evicted (waited longest for its request)", victim->peer.remote_ip, victim->peer.remote_port);
  }
  Close(*victim);
  return true;
}

void HttpFront::Impl::OnEvent(Conn& c, std::uint32_t events) {
  if ((events & EPOLLERR) != 0) {
    Close(c);
    return;
  }
  if ((events & EPOLLOUT) != 0 && !c.out.empty()) {
    if (!Flush(c)) return;
    if (c.state == State::kWriting && c.out.empty()) AfterWrite(c);
    if (c.dead) return;
  }
  if ((events & (EPOLLIN | EPOLLHUP)) != 0) {
    switch (c.state) {
      case State::kReading: OnReadable(c); break;
      case State::kLingering: Drain(c); break;
      case State::kProcessing:
      case State::kWriting:
        // Not reading now; a hang-up means no one is left to answer.
        if ((events & EPOLLHUP) != 0) Close(c);
        break;
    }
  }
}

void HttpFront::Impl::OnReadable(Conn& c) {
  const std::size_t cap = options.limits.max_head_bytes + options.limits.max_body_bytes;
  for (int i = 0; i < kReadsPerWakeup && c.in.size() < cap && !c.peer_eof; ++i) {
    const std::size_t want = std::min(read_buf.size(), cap - c.in.size());
    const ssize_t n = recv(c.fd, read_buf.data(), want, 0);
    if (n > 0) {
      c.in.append(read_buf.data(), static_cast<std::size_t>(n));
      if (static_cast<std::size_t>(n) < want) break;
    } else if (n == 0) {
      c.peer_eof = true;
    } else if (errno == EINTR) {
      --i;
    } else if (errno == EAGAIN || errno == EWOULDBLOCK) {
      break;
    } else {
      Close(c);
      return;
    }
  }
  Advance(c);
}

// Frames the next request in c.in: refuses it, waits for more, or hands it to a worker.
void HttpFront::Impl::Advance(Conn& c) {
  if (c.dead || c.state != State::kReading) return;
  if (c.in.empty()) {
    if (c.peer_eof) Close(c);
    return;
  }
  const HeadVerdict verdict = c.scanner.Scan(c.in);
  if (verdict == HeadVerdict::kIncomplete) {
    if (c.peer_eof) Close(c);  // the peer stopped sending half-way: no one to answer
    return;
  }
  if (verdict != HeadVerdict::kComplete) {
    Refuse(c, verdict, c.scanner.error());
    return;
  }
  const RequestHead& head = c.scanner.head();
  if (c.in.size() >= head.total_bytes()) {
    Dispatch(c, head.total_bytes());
    return;
  }
  if (c.peer_eof) {
    Close(c);
    return;
  }
  if (head.expect_continue && !head.http10 && !c.continue_sent) {
    // The client waits for this before it sends the body (within the limit, checked above).
    c.out.append(kContinue);
    c.continue_sent = true;
    if (!Flush(c)) return;
  }
  SetInterest(c);
}

void HttpFront::Impl::Dispatch(Conn& c, std::size_t bytes) {
  const bool urgent = c.scanner.head().urgent;
  Job job;
  job.id = c.id;
  job.request = c.in.substr(0, bytes);
  job.peer = c.peer;
  job.continue_sent = c.continue_sent;
  c.in.erase(0, bytes);
  if (c.in.empty() && c.in.capacity() > kReadChunk) std::string().swap(c.in);
  c.scanner.Reset();
  ++c.served;
  job.close = stopping || c.served >= options.max_requests_per_connection;
  c.close_after_write = job.close;
  c.state = State::kProcessing;
  SetInterest(c);
  {
    std::lock_guard lock(jobs_mutex);
    (urgent ? urgent_jobs : jobs).push_back(std::move(job));
  }
  jobs_cv.notify_one();
}

void HttpFront::Impl::Refuse(Conn& c, HeadVerdict verdict, const std::string& message) {
  ApiError error;
  switch (verdict) {
    case HeadVerdict::kUriTooLong:
      counters.Refused(EdgeRefusal::kUriTooLong);
      error = MakeError(414, "uri_too_long", message);
      break;
    case HeadVerdict::kHeaderTooLarge:
      counters.Refused(EdgeRefusal::kHeaderTooLarge);
      error = MakeError(431, "header_too_large", message);
      break;
    case HeadVerdict::kLengthRequired:
      counters.Refused(EdgeRefusal::kLengthRequired);
      error = MakeError(411, "length_required", message);
      break;
    case HeadVerdict::kPayloadTooLarge:
      counters.Refused(EdgeRefusal::kPayloadTooLarge);
      error = MakeError(413, "payload_too_large", message);
      break;
    default:
      counters.Refused(EdgeRefusal::kBadRequest);
      error = MakeError(400, "bad_request", message);
      break;
  }
  SendFinal(c, error);
}

// A reply of the front's own; the connection closes after it, and the rest
// of the request (a body it will not read) is drained, never buffered.
void HttpFront::Impl::SendFinal(Conn& c, const ApiError& error) {
  spdlog::debug("http {}:{}: {} {}", c.peer.remote_ip, c.peer.remote_port, error.status, error.message);
  c.in.clear();
  std::string().swap(c.in);
  c.out.append(ErrorReply(error));
  c.close_after_write = true;
  c.state = State::kWriting;
  c.deadline = Clock::now() + options.write_timeout;
  if (!Flush(c)) return;
  if (c.out.empty()) {
    AfterWrite(c);
  } else {
    SetInterest(c);
  }
}

void HttpFront::Impl::OnDone(Done& d) {
  const auto it = conns.find(d.id);
  if (it == conns.end() || it->second->dead) return;  // the client left meanwhile
  Conn& c = *it->second;
  c.out.append(d.reply.bytes);
  c.close_after_write = c.close_after_write || d.reply.close || stopping;
  c.state = State::kWriting;
  c.deadline = Clock::now() + options.write_timeout;
  if (!Flush(c)) return;
  if (c.out.empty()) {
    AfterWrite(c);
  } else {
    SetInterest(c);
  }
}

// Sends what it can without blocking; false if the connection was closed.
bool HttpFront::Impl::Flush(Conn& c) {
  while (c.out_sent < c.out.size()) {
    const ssize_t n = send(c.fd, c.out.data() + c.out_sent, c.out.size() - c.out_sent, MSG_NOSIGNAL | MSG_DONTWAIT);
    if (n > 0) {
      c.out_sent += static_cast<std::size_t>(n);
    } else if (n < 0 && errno == EINTR) {
      continue;
    } else if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
      SetInterest(c);
      return true;
    } else {
      Close(c);
      return false;
    }
  }
  c.out.clear();
  if (c.out.capacity() > kReadChunk) std::string().swap(c.out);
  c.out_sent = 0;
  if (c.state != State::kWriting) SetInterest(c);  // kWriting goes on in AfterWrite
  return true;
}

// The reply is out: the next request (maybe already buffered), or close.
void HttpFront::Impl::AfterWrite(Conn& c) {
  if (c.close_after_write) {
    if (stopping) {
      Close(c);
    } else {
      Linger(c);
    }
    return;
  }
  c.state = State::kReading;
  c.ready = Clock::now();
  c.deadline = c.ready + options.request_timeout;
  c.continue_sent = false;
  SetInterest(c);
  Advance(c);
}

void HttpFront::Impl::Linger(Conn& c) {
  shutdown(c.fd, SHUT_WR);
  c.state = State::kLingering;
  c.ready = Clock::now();
  c.deadline = c.ready + options.linger;
  std::string().swap(c.in);
  if (c.peer_eof) {
    Close(c);
    return;
  }
  SetInterest(c);
}

void HttpFront::Impl::Drain(Conn& c) {
  std::size_t drained = 0;
  while (drained < kLingerBytesPerWakeup) {
    const ssize_t n = recv(c.fd, read_buf.data(), read_buf.size(), 0);
    if (n > 0) {
      drained += static_cast<std::size_t>(n);
    } else if (n < 0 && errno == EINTR) {
      continue;
    } else if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
      return;
    } else {
      Close(c);
      return;
    }
  }
}

void HttpFront::Impl::Close(Conn& c) {
  if (c.dead) return;
  c.dead = true;
  close(c.fd);  // also leaves the epoll set
  c.fd = -1;
  --live;
  counters.Closed();
  graveyard.push_back(c.id);
}

void HttpFront::Impl::SetInterest(Conn& c) {
  if (c.dead) return;
  std::uint32_t want = 0;
  switch (c.state) {
    case State::kReading: want = EPOLLIN; break;
    case State::kProcessing: want = 0; break;  // EPOLLHUP and EPOLLERR still arrive
    case State::kWriting: want = 0; break;  // EPOLLOUT below while bytes are pending
    case State::kLingering: want = EPOLLIN; break;
  }
  if (c.out_sent < c.out.size()) want |= EPOLLOUT;
  if (want == c.events) return;
  epoll_event ev{};
  ev.events = want;
  ev.data.u64 = c.id;
  epoll_ctl(epoll_fd, EPOLL_CTL_MOD, c.fd, &ev);
  c.events = want;
}

// Applies every deadline that passed; returns the epoll timeout until the next one.
int HttpFront::Impl::CheckDeadlines(Clock::time_point now) {
  Clock::time_point next = now + std::chrono::seconds(1);
  for (auto& [id, cp] : conns) {
    Conn& c = *cp;
    if (c.dead || c.state == State::kProcessing) continue;
    if (now < c.deadline) {
      next = std::min(next, c.deadline);
      continue;
    }
    switch (c.state) {
      case State::kReading:
        if (c.in.empty()) {
          counters.TimedOut(EdgeTimeout::kIdle);
          Close(c);
        } else {
          counters.TimedOut(EdgeTimeout::kRequest);
          counters.Refused(EdgeRefusal::kRequestTimeout);
          const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(options.request_timeout).count();
          SendFinal(c, MakeError(408, "request_timeout",
                                 fmt::format("The request (head and body) did not arrive within {:g} s.", static_cast<double>(ms) / 1000.0)));
          if (!c.dead) next = std::min(next, c.deadline);
        }
        break;
      case State::kWriting:
        counters.TimedOut(EdgeTimeout::kWrite);
        Close(c);
        break;
      case State::kLingering:
      case State::kProcessing:
        Close(c);
        break;
    }
  }
  if (stopping) next = std::min(next, stop_deadline);
  const auto wait = std::chrono::ceil<std::chrono::milliseconds>(next - now).count();
  return static_cast<int>(std::clamp<long long>(wait, 0, 1000));
}

HttpFront::HttpFront(HttpFrontOptions options, ProcessingServer& server, HttpEdgeCounters& counters)
    : impl_(std::make_unique<Impl>(std::move(options), server, counters)) {}

HttpFront::~HttpFront() = default;

bool HttpFront::Bind() { return impl_->Bind(); }

int HttpFront::port() const { return impl_->port; }

void HttpFront::Run() { impl_->Run(); }

void HttpFront::Stop() {
  impl_->stop_requested = true;
  impl_->Wake();
}

}  // namespace mecanumd::server
