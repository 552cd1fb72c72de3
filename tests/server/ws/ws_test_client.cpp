#include "tests/server/ws/ws_test_client.hpp"

#include <boost/asio/connect.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/post.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>

#include <condition_variable>
#include <deque>
#include <future>
#include <mutex>
#include <set>
#include <thread>

namespace mecanumd::test {

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using tcp = net::ip::tcp;

struct WsTestClient::Impl {
  net::io_context ioc;
  std::optional<net::executor_work_guard<net::io_context::executor_type>> work;
  websocket::stream<beast::tcp_stream> ws{ioc};
  beast::flat_buffer buffer;
  std::thread thread;
  WsClientOptions options;
  std::string refusal_body;

  mutable std::mutex mutex;
  std::condition_variable cv;
  std::vector<WsMessage> messages;
  std::size_t cursor{0};
  std::size_t telemetry{0};
  std::vector<Clock::time_point> telemetry_times;
  bool closed{false};
  int close_code{0};
  bool reading{false};

  std::deque<std::pair<std::string, bool>> writes;  // I/O thread only
  bool writing{false};

  void Read() {
    ws.async_read(buffer, [this](beast::error_code ec, std::size_t) {
      if (ec) {
        std::lock_guard lock(mutex);
        closed = true;
        close_code = ec == websocket::error::closed ? static_cast<int>(ws.reason().code) : 0;
        cv.notify_all();
        return;
      }
      WsMessage m;
      m.text = beast::buffers_to_string(buffer.data());
      m.binary = ws.got_binary();
      m.received = Clock::now();
      buffer.consume(buffer.size());
      {
        std::lock_guard lock(mutex);
        const bool is_telemetry = m.text.rfind("{", 0) == 0 && m.text.find("\"type\":\"telemetry\"") != std::string::npos;
        if (is_telemetry) {
          ++telemetry;
          telemetry_times.push_back(m.received);
        }
        if (options.keep_messages || !is_telemetry) messages.push_back(std::move(m));
      }
      cv.notify_all();
      Read();
    });
  }

  void Write() {
    if (writing || writes.empty()) return;
    writing = true;
    ws.binary(writes.front().second);
    ws.async_write(net::buffer(writes.front().first), [this](beast::error_code ec, std::size_t) {
      writing = false;
      writes.pop_front();
      if (ec) {
        writes.clear();
        return;
      }
      Write();
    });
  }

  void Enqueue(std::string data, bool binary) {
    net::post(ioc, [this, data = std::move(data), binary]() mutable {
      writes.emplace_back(std::move(data), binary);
      Write();
    });
  }

  template <typename Pred>
  std::optional<nlohmann::json> NextMatching(std::chrono::milliseconds timeout, Pred pred) {
    std::unique_lock lock(mutex);
    const auto deadline = Clock::now() + timeout;
    for (;;) {
      while (cursor < messages.size()) {
        const WsMessage& m = messages[cursor++];
        nlohmann::json j = nlohmann::json::parse(m.text, nullptr, false);
        if (pred(j)) return j;
      }
      if (closed) return std::nullopt;
      if (cv.wait_until(lock, deadline) == std::cv_status::timeout && cursor >= messages.size()) return std::nullopt;
    }
  }
};

WsTestClient::WsTestClient() : impl_(std::make_unique<Impl>()) {}

WsTestClient::~WsTestClient() {
  Abort();
  impl_->work.reset();
  impl_->ioc.stop();
  if (impl_->thread.joinable()) impl_->thread.join();
}

int WsTestClient::Connect(int port, const WsClientOptions& options) {
  Impl& m = *impl_;
  m.options = options;
  std::promise<int> result;
  auto future = result.get_future();
  auto& socket = beast::get_lowest_layer(m.ws).socket();
  const tcp::endpoint ep(net::ip::make_address(options.host), static_cast<unsigned short>(port));
  socket.open(ep.protocol());
  if (options.rcvbuf_bytes > 0) socket.set_option(net::socket_base::receive_buffer_size(options.rcvbuf_bytes));
  m.ws.set_option(websocket::stream_base::decorator([bearer = options.bearer, origin = options.origin,
                                                     host = options.host_header](websocket::request_type& req) {
    if (bearer) req.set(http::field::authorization, "Bearer " + *bearer);
    if (origin) req.set(http::field::origin, *origin);
    if (host) req.set(http::field::host, *host);
  }));
  m.ws.read_message_max(64u << 20);
  auto response = std::make_shared<websocket::response_type>();
  beast::get_lowest_layer(m.ws).expires_after(options.timeout);
  beast::get_lowest_layer(m.ws).async_connect(ep, [&m, &result, response, options, port](beast::error_code ec) {
    if (ec) {
      result.set_value(0);
      return;
    }
    m.ws.async_handshake(*response, options.host + ":" + std::to_string(port), options.target,
                         [&m, &result, response](beast::error_code ec2) {
                           beast::get_lowest_layer(m.ws).expires_never();
                           if (ec2) {
                             m.refusal_body = response->body();
                             result.set_value(static_cast<int>(response->result_int()));
                             return;
                           }
                           result.set_value(101);
                         });
  });
  m.work.emplace(net::make_work_guard(m.ioc));
  m.thread = std::thread([&m] { m.ioc.run(); });
  const int status = future.get();
  if (status == 101 && options.read) StartReading();
  if (status != 101) {
    std::lock_guard lock(m.mutex);
    m.closed = true;
  }
  return status;
}

std::string WsTestClient::refusal_body() const { return impl_->refusal_body; }

void WsTestClient::StartReading() {
  net::post(impl_->ioc, [this] {
    if (impl_->reading) return;
    impl_->reading = true;
    impl_->Read();
  });
}

void WsTestClient::Send(const std::string& text) { impl_->Enqueue(text, false); }
void WsTestClient::SendBinary(const std::string& data) { impl_->Enqueue(data, true); }

std::optional<nlohmann::json> WsTestClient::Next(std::chrono::milliseconds timeout) {
  return impl_->NextMatching(timeout, [](const nlohmann::json&) { return true; });
}

std::optional<nlohmann::json> WsTestClient::NextOfType(std::string_view type, std::chrono::milliseconds timeout) {
  return impl_->NextMatching(timeout, [type](const nlohmann::json& j) { return j.is_object() && j.value("type", "") == type; });
}

std::optional<nlohmann::json> WsTestClient::NextReply(std::chrono::milliseconds timeout) {
  return impl_->NextMatching(timeout, [](const nlohmann::json& j) { return !(j.is_object() && j.value("type", "") == "telemetry"); });
}

double WsTestClient::MeasureTelemetryRate(std::chrono::milliseconds settle, std::chrono::milliseconds window) const {
  std::this_thread::sleep_for(settle);
  const auto t0 = Clock::now();
  std::this_thread::sleep_for(window);
  const auto t1 = Clock::now();
  return static_cast<double>(CountTelemetry(t0, t1)) / std::chrono::duration<double>(t1 - t0).count();
}

std::size_t WsTestClient::CountTelemetry(Clock::time_point from, Clock::time_point to) const {
  std::lock_guard lock(impl_->mutex);
  std::size_t n = 0;
  for (const auto& t : impl_->telemetry_times) n += (t >= from && t < to) ? 1 : 0;
  return n;
}

std::size_t WsTestClient::telemetry_count() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->telemetry;
}

std::vector<WsMessage> WsTestClient::Messages() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->messages;
}

std::optional<int> WsTestClient::WaitClosed(std::chrono::milliseconds timeout) {
  std::unique_lock lock(impl_->mutex);
  if (!impl_->cv.wait_for(lock, timeout, [this] { return impl_->closed; })) return std::nullopt;
  return impl_->close_code;
}

bool WsTestClient::closed() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->closed;
}

void WsTestClient::Close() {
  if (!impl_->thread.joinable() || closed()) return;
  net::post(impl_->ioc, [this] {
    impl_->ws.async_close(websocket::close_code::normal, [](beast::error_code) {});
  });
  (void)WaitClosed(std::chrono::milliseconds(2000));
}

void WsTestClient::Abort() {
  if (!impl_->thread.joinable()) return;
  std::promise<void> done;
  auto f = done.get_future();
  net::post(impl_->ioc, [this, &done] {
    beast::error_code ignored;
    beast::get_lowest_layer(impl_->ws).socket().close(ignored);
    done.set_value();
  });
  f.wait_for(std::chrono::seconds(2));
}

std::vector<std::string> KeyPaths(const nlohmann::json& value) {
  std::set<std::string> out;
  std::vector<std::pair<const nlohmann::json*, std::string>> stack{{&value, ""}};
  while (!stack.empty()) {
    auto [node, prefix] = stack.back();
    stack.pop_back();
    if (node->is_object()) {
      for (auto it = node->begin(); it != node->end(); ++it) {
        const std::string path = prefix.empty() ? it.key() : prefix + "/" + it.key();
        out.insert(path);
        stack.emplace_back(&it.value(), path);
      }
    } else if (node->is_array() && !node->empty()) {
      stack.emplace_back(&node->front(), prefix + "[]");
    }
  }
  return {out.begin(), out.end()};
}

}  // namespace mecanumd::test
