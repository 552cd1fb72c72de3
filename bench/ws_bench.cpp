// ws_bench: N WebSocket clients subscribed to telemetry against a running
// mecanumd, for a fixed time. Prints the delivered rate per client (min and
// median, as a share of the subscribed rate), the server's CPU use (utime +
// stime from /proc/PID/stat) and the loop's wake-up p99 (GET /api/v1/state
// loop.latency_us.p99, a one-second window, sampled once a second).
//
//   ws_bench --ws-port P --http-port H --pid PID [--clients N] [--rate HZ]
//            [--seconds S] [--warmup S] [--token T] [--host ADDR]
//
// One io_context on one thread drives every client, so the load generator
// stays small next to the server. Output: a header line and one result line
// of key=value pairs (bench/ws_bench.sh turns them into the table).

#include <boost/asio/connect.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>
#include <httplib.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <unistd.h>
#include <vector>

namespace {

namespace beast = boost::beast;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using tcp = net::ip::tcp;
using Clock = std::chrono::steady_clock;

struct Args {
  std::string host{"127.0.0.1"};
  int ws_port{8081};
  int http_port{8080};
  int pid{0};
  int clients{1};
  double rate_hz{50.0};
  double seconds{10.0};
  double warmup_s{2.0};
  std::string token;
};

[[noreturn]] void Usage() {
  std::cerr << "usage: ws_bench --ws-port P --http-port H --pid PID [--clients N] [--rate HZ] [--seconds S]\n"
               "                [--warmup S] [--token T] [--host ADDR]\n";
  std::exit(2);
}

Args Parse(int argc, char** argv) {
  Args a;
  for (int i = 1; i < argc; ++i) {
    const std::string f = argv[i];
    if (i + 1 >= argc) Usage();
    const std::string v = argv[++i];
    if (f == "--host") a.host = v;
    else if (f == "--ws-port") a.ws_port = std::stoi(v);
    else if (f == "--http-port") a.http_port = std::stoi(v);
    else if (f == "--pid") a.pid = std::stoi(v);
    else if (f == "--clients") a.clients = std::stoi(v);
    else if (f == "--rate") a.rate_hz = std::stod(v);
    else if (f == "--seconds") a.seconds = std::stod(v);
    else if (f == "--warmup") a.warmup_s = std::stod(v);
    else if (f == "--token") a.token = v;
    else Usage();
  }
  return a;
}

double CpuSeconds(int pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string all((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto paren = all.rfind(')');
  if (paren == std::string::npos) return 0.0;
  std::istringstream fields(all.substr(paren + 2));
  std::string f;
  double utime = 0;
  double stime = 0;
  for (int i = 3; i <= 15 && fields >> f; ++i) {
    if (i == 14) utime = std::stod(f);
    if (i == 15) stime = std::stod(f);
  }
  return (utime + stime) / static_cast<double>(sysconf(_SC_CLK_TCK));
}

struct Client {
  explicit Client(net::io_context& ioc) : ws(ioc) {}
  websocket::stream<tcp::socket> ws;
  beast::flat_buffer buffer;
  std::atomic<std::uint64_t> telemetry{0};
  std::atomic<bool> closed{false};

  void Read() {
    ws.async_read(buffer, [this](beast::error_code ec, std::size_t) {
      if (ec) {
        closed = true;
        return;
      }
      const auto data = buffer.cdata();
      const std::string_view text(static_cast<const char*>(data.data()), data.size());
      if (text.find("\"type\":\"telemetry\"") != std::string_view::npos) telemetry.fetch_add(1, std::memory_order_relaxed);
      buffer.consume(buffer.size());
      Read();
    });
  }
};

double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const auto rank = static_cast<std::size_t>(std::min<double>(static_cast<double>(v.size()) - 1, p * static_cast<double>(v.size() - 1) + 0.5));
  return v[rank];
}

}  // namespace

int main(int argc, char** argv) {
  const Args args = Parse(argc, argv);
  net::io_context ioc;
  std::vector<std::unique_ptr<Client>> clients;
  const tcp::endpoint ep(net::ip::make_address(args.host), static_cast<unsigned short>(args.ws_port));
  const std::string target = args.token.empty() ? "/api/v1/ws" : "/api/v1/ws?token=" + args.token;
  const std::string subscribe = nlohmann::json{{"type", "subscribe"}, {"rate_hz", args.rate_hz}}.dump();
  for (int i = 0; i < args.clients; ++i) {
    auto c = std::make_unique<Client>(ioc);
    try {
      c->ws.next_layer().connect(ep);
      c->ws.handshake(args.host + ":" + std::to_string(args.ws_port), target);
      c->ws.write(net::buffer(subscribe));
    } catch (const std::exception& e) {
      std::cerr << "ws_bench: client " << i << ": " << e.what() << "\n";
      return 1;
    }
    c->Read();
    clients.push_back(std::move(c));
  }
  std::thread io([&ioc] { ioc.run(); });

  httplib::Client http(args.host, args.http_port);
  http.set_read_timeout(2, 0);
  const auto state = [&http]() -> nlohmann::json {
    auto res = http.Get("/api/v1/state");
    return res && res->status == 200 ? nlohmann::json::parse(res->body) : nlohmann::json();
  };

  std::this_thread::sleep_for(std::chrono::duration<double>(args.warmup_s));
  std::vector<std::uint64_t> c0;
  for (auto& c : clients) c0.push_back(c->telemetry.load());
  const double cpu0 = CpuSeconds(args.pid);
  const nlohmann::json s0 = state();
  const auto t0 = Clock::now();

  std::vector<double> p99_samples;
  const auto end = t0 + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(args.seconds));
  for (auto next = t0 + std::chrono::seconds(1); next <= end; next += std::chrono::seconds(1)) {
    std::this_thread::sleep_until(next);
    const nlohmann::json s = state();
    if (s.is_object()) p99_samples.push_back(s["loop"]["latency_us"]["p99"].get<double>());
  }
  std::this_thread::sleep_until(end);
  std::vector<std::uint64_t> c1;
  for (auto& c : clients) c1.push_back(c->telemetry.load());
  const double cpu1 = CpuSeconds(args.pid);
  const auto t1 = Clock::now();
  const nlohmann::json s1 = state();

  const double wall_s = std::chrono::duration<double>(t1 - t0).count();
  std::vector<double> share;
  int closed = 0;
  for (std::size_t i = 0; i < clients.size(); ++i) {
    share.push_back(static_cast<double>(c1[i] - c0[i]) / (args.rate_hz * wall_s));
    closed += clients[i]->closed ? 1 : 0;
  }
  const double overruns = s0.is_object() && s1.is_object()
                              ? static_cast<double>(s1["loop"]["overruns"].get<std::uint64_t>() - s0["loop"]["overruns"].get<std::uint64_t>())
                              : -1;
  std::printf("clients=%d rate_hz=%g seconds=%.2f delivered_min_pct=%.2f delivered_median_pct=%.2f "
              "rate_min_hz=%.2f rate_median_hz=%.2f server_cpu_pct=%.1f loop_p99_us_median=%.1f loop_p99_us_max=%.1f "
              "loop_overruns=%.0f closed=%d\n",
              args.clients, args.rate_hz, wall_s, 100.0 * Percentile(share, 0.0), 100.0 * Percentile(share, 0.5),
              args.rate_hz * Percentile(share, 0.0), args.rate_hz * Percentile(share, 0.5), 100.0 * (cpu1 - cpu0) / wall_s,
              Percentile(p99_samples, 0.5), p99_samples.empty() ? 0.0 : *std::max_element(p99_samples.begin(), p99_samples.end()),
              overruns, closed);
  std::fflush(stdout);

  for (auto& c : clients) {
    net::post(ioc, [&c] {
      c->ws.async_close(websocket::close_code::normal, [](beast::error_code) {});
    });
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  ioc.stop();
  io.join();
  return 0;
}
