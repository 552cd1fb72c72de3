// The Beast side of /api/v1/ws: acceptor, one session per connection (on its
// own strand, one write in flight, a bounded Outbox), and one telemetry tick
// timer that serialises each sample once and offers the shared string to every
// subscriber. The protocol itself lives in ws_protocol.cpp, the queue policy
// in ws_outbox.cpp and the upgrade checks in ws_upgrade.cpp; this is the only
// translation unit that includes Beast.

#include "server/ws/ws_server.hpp"

#include "core/loop/control_loop.hpp"
#include "server/ws/ws_outbox.hpp"
#include "server/ws/ws_protocol.hpp"
#include "server/ws/ws_upgrade.hpp"
#include "server/request_json.hpp"

#include <boost/asio/executor_work_guard.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/strand.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <unordered_map>
#include <vector>

namespace mecanumd::server {

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using tcp = net::ip::tcp;
using Clock = std::chrono::steady_clock;

namespace {

constexpr auto kUpgradeReadTimeout = std::chrono::seconds(5);  // the HTTP upgrade request must arrive by then
// Connections still sending their upgrade request; beyond this a new one is
// closed at once, so idle or trickling sockets cannot use up file descriptors
// (the REST port's e-stop needs them too).
constexpr int kMaxPendingUpgrades = 64;
constexpr auto kHandshakeTimeout = std::chrono::seconds(10);    // also bounds the closing handshake
constexpr auto kCloseGrace = std::chrono::milliseconds(1000);   // then the TCP connection is cut
constexpr auto kAcceptRetryDelay = std::chrono::milliseconds(100);
constexpr auto kStopTimeout = std::chrono::seconds(3);
constexpr std::uint32_t kMaxUpgradeHeaderBytes = 8 * 1024;
// Messages are read in chunks of this size and their length checked against
// websocket.max_message_bytes here, not by Beast's read_message_max: Beast's
// own "message too big" failure closes the socket with the rest of the
// message unread, so the kernel answers with a reset that can overtake the
// 1009 close frame. Our check closes with the normal closing handshake (which
// drains the rest); read_message_max stays as a backstop for frames that
// declare a size far beyond the limit.
constexpr std::size_t kReadChunkBytes = 16 * 1024;
constexpr std::size_t kBackstopFactor = 16;
// The kernel's send buffer per client. Telemetry is at most ~3 KB x 200 Hz, so
// this covers a few hundred ms of round trip; a fixed size (instead of the
// autotuned up-to-4 MiB) bounds kernel memory per client and lets a client
// that stops reading show up as a stalled write within about a second.
constexpr int kSendBufferBytes = 256 * 1024;

std::string_view View(beast::string_view s) { return {s.data(), s.size()}; }

std::string Peer(const tcp::socket& socket) {
  beast::error_code ec;
  const tcp::endpoint ep = socket.remote_endpoint(ec);
  return ec ? std::string("?") : ep.address().to_string() + ":" + std::to_string(ep.port());
}

// Errors that are just the end of a connection, not worth more than debug.
bool Expected(const beast::error_code& ec) {
  return ec == net::error::operation_aborted || ec == websocket::error::closed || ec == net::error::eof ||
         ec == net::error::connection_reset || ec == net::error::broken_pipe || ec == beast::error::timeout ||
         ec == http::error::end_of_stream;
}

}  // namespace

class Session;

// What the sessions, the acceptor and the ticker share. Outlives every session
// (WsServer::Impl destroys the io_context, and with it any handler, first).
struct Shared {
  struct Entry {
    std::weak_ptr<Session> session;
    double rate_hz{0.0};  ///< 0: not subscribed
  };

  WsServerOptions options;
  ControlLoop& loop;
  CommandService& commands;
  ConfigStore& config;
  double loop_rate_hz;
  ws::Protocol protocol;

  std::atomic<int> slots{0};  ///< upgraded (or upgrading) clients, bounded by max_clients
  std::atomic<int> pending_upgrades{0};  ///< accepted, upgrade request not yet read
  std::atomic<std::uint64_t> rate_limited{0};
  std::atomic<std::uint64_t> refused_busy{0};
  std::atomic<SourceId> next_id{1};
  std::atomic<bool> stopping{false};
  std::atomic<std::uint64_t> telemetry_sent{0};
  std::atomic<std::uint64_t> telemetry_dropped{0};
  std::atomic<std::uint64_t> closed_backpressure{0};

  std::mutex mutex;  // guards entries only; never held while calling into a session
  std::unordered_map<SourceId, Entry> entries;
  std::function<void()> wake_ticker;

  Shared(WsServerOptions o, ControlLoop& l, CommandService& c, ConfigStore& store, double rate_hz)
      : options(std::move(o)), loop(l), commands(c), config(store), loop_rate_hz(rate_hz),
        protocol(c, std::min(ws::kMaxSubscribeRate_hz, rate_hz)) {}

  bool TryAcquireSlot() {
    int n = slots.load();
    while (n < options.limits.max_clients) {
      if (slots.compare_exchange_weak(n, n + 1)) return true;
    }
    return false;
  }
  void Register(SourceId id, const std::shared_ptr<Session>& s) {
    std::lock_guard lock(mutex);
    entries[id] = Entry{s, 0.0};
  }
  void Unregister(SourceId id) {
    std::lock_guard lock(mutex);
    entries.erase(id);
  }
  void SetRate(SourceId id, double rate_hz) {
    {
      std::lock_guard lock(mutex);
      auto it = entries.find(id);
      if (it == entries.end()) return;
      it->second.rate_hz = rate_hz;
    }
    if (rate_hz > 0.0 && wake_ticker) wake_ticker();
  }
  /// The live sessions; with `subscribed_only`, also the highest rate among them.
  std::vector<std::shared_ptr<Session>> Snapshot(bool subscribed_only, double* max_rate_hz = nullptr) {
    std::vector<std::shared_ptr<Session>> out;
    double max_rate = 0.0;
    std::lock_guard lock(mutex);
    out.reserve(entries.size());
    for (auto& [id, e] : entries) {
      if (subscribed_only && e.rate_hz <= 0.0) continue;
      if (auto s = e.session.lock()) {
        out.push_back(std::move(s));
        max_rate = std::max(max_rate, e.rate_hz);
      }
    }
    if (max_rate_hz) *max_rate_hz = max_rate;
    return out;
  }
};

// One connection: the HTTP upgrade, then the WebSocket. Every member is used
// only on the connection's strand (the socket's executor).
class Session : public std::enable_shared_from_this<Session> {
 public:
  Session(tcp::socket socket, Shared& shared, SourceId id)
      : ws_(std::move(socket)), shared_(shared), id_(id), close_timer_(ws_.get_executor()),
        budget_(shared.options.limits.max_commands_per_s, shared.options.limits.max_command_burst) {}

  ~Session() {
    EndPending();
    Release();
  }

  [[nodiscard]] SourceId id() const { return id_; }

  void Run() {
    net::dispatch(ws_.get_executor(), [self = shared_from_this()] { self->ReadRequest(); });
  }

  /// Any thread: a tick's frame (shared by every subscriber).
  void OfferTelemetry(ws::Frame frame, Clock::time_point tick) {
    net::post(ws_.get_executor(), [self = shared_from_this(), frame = std::move(frame), tick]() mutable {
      self->OnTelemetry(std::move(frame), tick);
    });
  }

  /// Any thread: server stopping.
  void Shutdown() {
    net::post(ws_.get_executor(), [self = shared_from_this()] {
      if (self->open_) {
        self->CloseWith(websocket::close_code::going_away, "server stopping");
      } else {
        self->Abort();
      }
    });
  }

 private:
  // ---- HTTP upgrade ----
  void ReadRequest() {
    if (shared_.stopping) return Abort();
    peer_ = Peer(beast::get_lowest_layer(ws_).socket());
    parser_.emplace();
    parser_->header_limit(kMaxUpgradeHeaderBytes);
    parser_->body_limit(0);
    beast::get_lowest_layer(ws_).expires_after(kUpgradeReadTimeout);
    http::async_read(ws_.next_layer(), buffer_, *parser_, beast::bind_front_handler(&Session::OnRequest, shared_from_this()));
  }

  void OnRequest(beast::error_code ec, std::size_t /*bytes*/) {
    EndPending();
    if (ec) {
      if (!Expected(ec)) spdlog::debug("ws {}: bad upgrade request: {}", peer_, ec.message());
      return Gone();
    }
    request_ = parser_->release();
    parser_.reset();
    ws::UpgradeRequest check;
    check.target = View(request_.target());
    check.authorization = View(request_[http::field::authorization]);
    if (request_.count(http::field::host) != 0) check.host = View(request_[http::field::host]);
    if (request_.count(http::field::origin) != 0) check.origin = View(request_[http::field::origin]);
    check.is_websocket_upgrade = websocket::is_upgrade(request_);
    if (auto refused = ws::CheckUpgrade(check, shared_.options.token, shared_.options.edge)) return Refuse(std::move(*refused));
    if (!shared_.TryAcquireSlot()) {
      return Refuse(MakeError(503, "too_many_clients",
                              "The server already has its maximum of " + std::to_string(shared_.options.limits.max_clients) +
                                  " WebSocket clients (websocket.max_clients)."));
    }
    holds_slot_ = true;

    beast::get_lowest_layer(ws_).expires_never();  // the websocket stream has its own timeouts
    const double idle_s = shared_.options.limits.idle_timeout_s;
    websocket::stream_base::timeout timeouts{};
    timeouts.handshake_timeout = kHandshakeTimeout;
    timeouts.idle_timeout = idle_s > 0.0 ? std::chrono::duration_cast<websocket::stream_base::duration>(std::chrono::duration<double>(idle_s))
                                         : websocket::stream_base::none();
    timeouts.keep_alive_pings = true;
    ws_.set_option(timeouts);
    ws_.set_option(websocket::stream_base::decorator(
        [](websocket::response_type& res) { res.set(http::field::server, "mecanumd/" MECANUMD_VERSION); }));
    ws_.read_message_max(kBackstopFactor * static_cast<std::size_t>(shared_.options.limits.max_message_bytes));
    ws_.auto_fragment(false);
    ws_.text(true);
    ws_.async_accept(request_, beast::bind_front_handler(&Session::OnAccept, shared_from_this()));
  }

  void Refuse(ApiError e) {
    const auto status = static_cast<http::status>(e.status);
    auto res = std::make_shared<http::response<http::string_body>>(status, request_.version());
    res->set(http::field::server, "mecanumd/" MECANUMD_VERSION);
    res->set(http::field::content_type, "application/json");
    if (status == http::status::unauthorized) res->set(http::field::www_authenticate, "Bearer");
    res->keep_alive(false);
    res->body() = e.ToJson().dump();
    res->prepare_payload();
    spdlog::info("ws {}: upgrade refused ({} {})", peer_, e.status, e.code);
    http::async_write(ws_.next_layer(), *res, [self = shared_from_this(), res](beast::error_code, std::size_t) {
      beast::error_code ignored;
      beast::get_lowest_layer(self->ws_).socket().shutdown(tcp::socket::shutdown_send, ignored);
      self->Gone();
    });
  }

  void OnAccept(beast::error_code ec) {
    if (ec) {
      if (!Expected(ec)) spdlog::debug("ws {}: handshake failed: {}", peer_, ec.message());
      return Gone();
    }
    open_ = true;
    spdlog::info("ws {}: client {} connected", peer_, id_);
    Queue(ws::HelloMessage(*shared_.config.kinematics(), shared_.loop_rate_hz, id_, shared_.protocol.max_rate_hz(),
                           shared_.options.limits.max_message_bytes));
    ReadMessage();
  }

  // ---- reading ----
  void ReadMessage() {
    ws_.async_read_some(buffer_, kReadChunkBytes, beast::bind_front_handler(&Session::OnRead, shared_from_this()));
  }

  void OnRead(beast::error_code ec, std::size_t /*bytes*/) {
    const auto max_bytes = static_cast<std::size_t>(shared_.options.limits.max_message_bytes);
    if (ec) {
      if (ec == websocket::error::message_too_big) {
        spdlog::info("ws {}: client {} declared a message over {} bytes: closed 1009", peer_, id_, max_bytes);
      } else if (!Expected(ec)) {
        spdlog::info("ws {}: client {} read failed: {}", peer_, id_, ec.message());
      }
      return Gone();
    }
    if (closing_) return;
    if (buffer_.size() > max_bytes) {
      spdlog::info("ws {}: client {} sent a message over {} bytes: closed 1009", peer_, id_, max_bytes);
      buffer_ = beast::flat_buffer{};
      return CloseWith(websocket::close_code::too_big, "message too big");
    }
    if (!ws_.is_message_done()) return ReadMessage();
    if (!ws_.got_text()) {
      Queue(ws::ErrorMessage(ws::BinaryFrameError(), nullptr));
    } else {
      const auto data = buffer_.cdata();
      const bool within_budget = budget_.TryTake(Clock::now());
      if (!within_budget) shared_.rate_limited.fetch_add(1, std::memory_order_relaxed);
      ws::Outcome out = shared_.protocol.HandleText({static_cast<const char*>(data.data()), data.size()}, id_, within_budget);
      if (out.motion_accepted) commanded_ = true;
      if (out.subscription == ws::SubscriptionChange::kSubscribe) {
        schedule_.Start(out.rate_hz);
        shared_.SetRate(id_, out.rate_hz);
      } else if (out.subscription == ws::SubscriptionChange::kUnsubscribe) {
        schedule_.Stop();
        outbox_.DropTelemetry();
        shared_.SetRate(id_, 0.0);
      }
      if (out.reply) Queue(std::move(*out.reply));
    }
    buffer_.consume(buffer_.size());
    if (!closing_) ReadMessage();
  }

  // ---- writing: one write in flight, the Outbox holds the rest ----
  void Queue(std::string reply) {
    if (closing_) return;
    if (StalledTooLong()) return CloseForBacklog("send backlog");
    if (outbox_.PushReply(std::make_shared<const std::string>(std::move(reply))) == ws::Outbox::Push::kOverflow) {
      return CloseForBacklog("reply backlog over the limit");
    }
    WriteNext();
  }

  void OnTelemetry(ws::Frame frame, Clock::time_point tick) {
    if (!open_ || closing_ || !schedule_.active()) return;
    if (StalledTooLong()) return CloseForBacklog("send backlog");
    if (!schedule_.Take(tick)) return;
    if (outbox_.PushTelemetry(std::move(frame))) shared_.telemetry_dropped.fetch_add(1, std::memory_order_relaxed);
    WriteNext();
  }

  // Backed up: a write has not completed for backlog_close_s while more waits.
  [[nodiscard]] bool StalledTooLong() const {
    if (!writing_) return false;
    return std::chrono::duration<double>(Clock::now() - write_started_).count() > shared_.options.limits.backlog_close_s;
  }

  void WriteNext() {
    if (writing_ || closing_) return;
    in_flight_ = outbox_.Pop();
    if (!in_flight_) return;
    in_flight_is_telemetry_ = outbox_.last_pop_was_telemetry();
    writing_ = true;
    write_started_ = Clock::now();
    ws_.async_write(net::buffer(*in_flight_), beast::bind_front_handler(&Session::OnWrite, shared_from_this()));
  }

  void OnWrite(beast::error_code ec, std::size_t /*bytes*/) {
    writing_ = false;
    in_flight_.reset();
    if (ec) {
      if (!Expected(ec)) spdlog::info("ws {}: client {} write failed: {}", peer_, id_, ec.message());
      return Gone();
    }
    if (in_flight_is_telemetry_) shared_.telemetry_sent.fetch_add(1, std::memory_order_relaxed);
    WriteNext();
  }

  // ---- closing ----
  void CloseForBacklog(const char* why) {
    shared_.closed_backpressure.fetch_add(1, std::memory_order_relaxed);
    spdlog::warn("ws {}: client {} closed (1008): {} ({} bytes queued)", peer_, id_, why, outbox_.queued_bytes());
    CloseWith(websocket::close_code::policy_error, why);
  }

  // The closing handshake, queued behind a write in flight (Beast allows one
  // close beside one read and one write); a client that never reads cannot
  // take the close frame, so after kCloseGrace the TCP connection is cut.
  void CloseWith(websocket::close_code code, const char* reason) {
    if (closing_ || gone_) return;
    closing_ = true;
    ReleaseCommander();  // the robot stops now, not when the close completes
    shared_.SetRate(id_, 0.0);
    outbox_ = ws::Outbox{};
    ws_.async_close(websocket::close_reason(code, reason), [self = shared_from_this()](beast::error_code) { self->Gone(); });
    close_timer_.expires_after(kCloseGrace);
    close_timer_.async_wait([self = shared_from_this()](beast::error_code ec) {
      if (!ec) self->Abort();
    });
  }

  void EndPending() {
    if (!pending_) return;
    pending_ = false;
    shared_.pending_upgrades.fetch_sub(1);
  }

 public:
  /// Counts this session as waiting for its upgrade request (the acceptor's cap).
  void MarkPending() { pending_ = true; }

 private:
  void Abort() {
    beast::error_code ignored;
    beast::get_lowest_layer(ws_).cancel();
    beast::get_lowest_layer(ws_).socket().close(ignored);
  }

  void ReleaseCommander() {
    if (!commanded_) return;
    commanded_ = false;
    shared_.commands.ReleaseCommander(id_);
  }

  void Gone() {
    if (gone_) return;
    gone_ = true;
    closing_ = true;
    close_timer_.cancel();
    if (open_) spdlog::info("ws {}: client {} disconnected", peer_, id_);
    Release();
    Abort();  // cancels whatever is still pending so the session is freed
  }

  // Idempotent; also run by the destructor.
  void Release() {
    ReleaseCommander();
    if (!registered_released_) {
      registered_released_ = true;
      shared_.Unregister(id_);
    }
    if (holds_slot_) {
      holds_slot_ = false;
      shared_.slots.fetch_sub(1);
    }
  }

  websocket::stream<beast::tcp_stream> ws_;
  Shared& shared_;
  SourceId id_;
  std::string peer_;
  beast::flat_buffer buffer_;
  std::optional<http::request_parser<http::string_body>> parser_;
  http::request<http::string_body> request_;
  ws::Outbox outbox_;
  ws::RateSchedule schedule_;
  ws::Frame in_flight_;
  bool in_flight_is_telemetry_{false};
  bool writing_{false};
  Clock::time_point write_started_{};
  bool open_{false};
  bool closing_{false};
  bool gone_{false};
  bool holds_slot_{false};
  bool commanded_{false};
  bool registered_released_{false};
  bool pending_{false};
  net::steady_timer close_timer_;
  ws::CommandBudget budget_;
};

// One timer at the highest subscribed rate: each tick reads the loop's newest
// telemetry (lock-free), serialises it once, and offers it to every subscriber.
class Ticker {
 public:
  Ticker(net::io_context& ioc, Shared& shared) : strand_(net::make_strand(ioc)), timer_(strand_), shared_(shared) {}

  void Wake() {
    net::post(strand_, [this] {
      if (running_ || shared_.stopping) return;
      running_ = true;
      deadline_ = Clock::now();
      Tick();
    });
  }
  void Stop() {
    net::post(strand_, [this] { timer_.cancel(); });
  }

 private:
  void Tick() {
    double max_rate_hz = 0.0;
    auto subscribers = shared_.Snapshot(true, &max_rate_hz);
    if (subscribers.empty() || shared_.stopping) {
      running_ = false;
      return;
    }
    const Telemetry t = shared_.loop.ReadTelemetry();
    auto frame = std::make_shared<const std::string>(ws::TelemetryMessage(t, *shared_.config.kinematics(), shared_.loop.backend_kind()));
    for (auto& s : subscribers) s->OfferTelemetry(frame, deadline_);

    const auto period = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / max_rate_hz));
    deadline_ += period;
    const auto now = Clock::now();
    if (now - deadline_ > period) deadline_ = now;  // fell behind (stalled thread): resume, do not burst
    timer_.expires_at(deadline_);
    timer_.async_wait([this](beast::error_code ec) {
      if (ec) {
        running_ = false;
        return;
      }
      Tick();
    });
  }

  net::strand<net::io_context::executor_type> strand_;
  net::steady_timer timer_;
  Shared& shared_;
  bool running_{false};
  Clock::time_point deadline_{};
};

struct WsServer::Impl {
  Impl(WsServerOptions options, ControlLoop& loop, CommandService& commands, ConfigStore& config)
      : shared(std::move(options), loop, commands, config, config.config().loop.rate_hz) {}

  void Accept() {
    acceptor->async_accept(net::make_strand(ioc), [this](beast::error_code ec, tcp::socket socket) {
      if (ec == net::error::operation_aborted || shared.stopping) return;
      if (ec) {
        // e.g. out of file descriptors: wait instead of spinning.
        spdlog::warn("ws: accept failed: {}", ec.message());
        retry_timer->expires_after(kAcceptRetryDelay);
        retry_timer->async_wait([this](beast::error_code e) {
          if (!e) Accept();
        });
        return;
      }
      beast::error_code ignored;
      if (shared.pending_upgrades.fetch_add(1) >= kMaxPendingUpgrades) {
        shared.pending_upgrades.fetch_sub(1);
        shared.refused_busy.fetch_add(1, std::memory_order_relaxed);
        socket.close(ignored);
        Accept();
        return;
      }
      socket.set_option(tcp::no_delay(true), ignored);
      socket.set_option(net::socket_base::send_buffer_size(kSendBufferBytes), ignored);
      const SourceId id = shared.next_id.fetch_add(1);
      auto session = std::make_shared<Session>(std::move(socket), shared, id);
      session->MarkPending();
      shared.Register(id, session);
      session->Run();
      Accept();
    });
  }

  Shared shared;
  std::atomic<int> bound_port{0};
  bool started{false};
  bool stopped{false};
  std::vector<std::thread> threads;
  std::mutex threads_mutex;
  std::condition_variable threads_done_cv;
  int threads_running{0};
  // Declared after `shared`, so destroyed before it: handlers the io_context
  // still holds (and the sessions they keep alive) are freed while `shared` lives.
  net::io_context ioc{2};
  std::optional<tcp::acceptor> acceptor;
  std::optional<net::steady_timer> retry_timer;
  std::optional<Ticker> ticker;
  std::optional<net::executor_work_guard<net::io_context::executor_type>> work;
};

WsServer::WsServer(WsServerOptions options, ControlLoop& loop, CommandService& commands, ConfigStore& config)
    : impl_(std::make_unique<Impl>(std::move(options), loop, commands, config)) {}

WsServer::~WsServer() { Stop(); }

void WsServer::Start() {
  Impl& m = *impl_;
  if (m.started) return;
  const std::string where = m.shared.options.bind + ":" + std::to_string(m.shared.options.port);
  try {
    tcp::resolver resolver(m.ioc);
    const auto endpoints = resolver.resolve(m.shared.options.bind, std::to_string(m.shared.options.port),
                                            tcp::resolver::passive | tcp::resolver::numeric_service);
    const tcp::endpoint ep = *endpoints.begin();
    m.acceptor.emplace(net::make_strand(m.ioc));
    m.acceptor->open(ep.protocol());
    m.acceptor->set_option(net::socket_base::reuse_address(true));
    m.acceptor->bind(ep);
    m.acceptor->listen(net::socket_base::max_listen_connections);
    m.bound_port = m.acceptor->local_endpoint().port();
  } catch (const std::exception& e) {
    throw std::runtime_error("WebSocket server cannot listen on " + where + ": " + e.what());
  }
  m.retry_timer.emplace(m.acceptor->get_executor());
  m.ticker.emplace(m.ioc, m.shared);
  m.shared.wake_ticker = [&m] { m.ticker->Wake(); };
  m.work.emplace(net::make_work_guard(m.ioc));
  m.Accept();
  // 1 I/O thread on a machine of 2 cores or fewer (the loop has the other), else 2.
  const int n = std::thread::hardware_concurrency() > 2 ? 2 : 1;
  m.threads_running = n;
  for (int i = 0; i < n; ++i) {
    m.threads.emplace_back([&m] {
      for (;;) {
        try {
          m.ioc.run();
          break;
        } catch (const std::exception& e) {
          spdlog::error("ws: I/O thread caught: {}", e.what());
        }
      }
      std::lock_guard lock(m.threads_mutex);
      --m.threads_running;
      m.threads_done_cv.notify_all();
    });
  }
  m.started = true;
}

void WsServer::Stop() {
  Impl& m = *impl_;
  if (!m.started || m.stopped) return;
  m.stopped = true;
  m.shared.stopping = true;
  net::post(m.acceptor->get_executor(), [&m] {
    beast::error_code ignored;
    m.acceptor->close(ignored);
    m.retry_timer->cancel();
  });
  m.ticker->Stop();
  for (auto& s : m.shared.Snapshot(false)) s->Shutdown();
  m.work.reset();
  {
    std::unique_lock lock(m.threads_mutex);
    if (!m.threads_done_cv.wait_for(lock, kStopTimeout, [&m] { return m.threads_running == 0; })) {
      spdlog::warn("ws: clients did not close within {} s; stopping the I/O threads", kStopTimeout.count());
      m.ioc.stop();
    }
  }
  for (auto& t : m.threads) t.join();
  m.threads.clear();
}

int WsServer::port() const { return impl_->bound_port.load(); }

WsStats WsServer::stats() const {
  const Shared& s = impl_->shared;
  WsStats out;
  out.clients = static_cast<std::uint64_t>(std::max(0, s.slots.load()));
  out.telemetry_sent = s.telemetry_sent.load(std::memory_order_relaxed);
  out.telemetry_dropped = s.telemetry_dropped.load(std::memory_order_relaxed);
  out.clients_closed_backpressure = s.closed_backpressure.load(std::memory_order_relaxed);
  out.messages_rate_limited = s.rate_limited.load(std::memory_order_relaxed);
  out.upgrades_refused_busy = s.refused_busy.load(std::memory_order_relaxed);
  return out;
}

}  // namespace mecanumd::server
