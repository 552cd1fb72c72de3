#include "server/fleet/mqtt_client.hpp"

#include <mosquitto.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cstring>
#include <thread>

namespace mecanumd::server {

namespace {

struct LibInit {
  LibInit() { mosquitto_lib_init(); }
  ~LibInit() { mosquitto_lib_cleanup(); }
};

void EnsureLib() { static LibInit init; }

}  // namespace

BrokerAddress ParseBrokerUrl(const std::string& url) {
  BrokerAddress out;
  std::string rest;
  if (url.rfind("mqtt://", 0) == 0) {
    rest = url.substr(7);
  } else if (url.rfind("mqtts://", 0) == 0) {
    rest = url.substr(8);
    out.tls = true;
    out.port = 8883;
  } else {
    throw std::invalid_argument("must be mqtt://HOST[:PORT] or mqtts://HOST[:PORT], got \"" + url + "\"");
  }
  if (!rest.empty() && rest.back() == '/') rest.pop_back();
  std::string host = rest;
  if (!rest.empty() && rest.front() == '[') {  // [v6]:port
    const auto close = rest.find(']');
    if (close == std::string::npos) throw std::invalid_argument("has an unclosed '[' in \"" + url + "\"");
    host = rest.substr(1, close - 1);
    rest = rest.substr(close + 1);
    if (!rest.empty() && rest.front() != ':') throw std::invalid_argument("has text after ']' in \"" + url + "\"");
    if (!rest.empty()) rest = rest.substr(1);
    else rest.clear();
    if (!rest.empty()) {
      int port = 0;
      const auto [p, ec] = std::from_chars(rest.data(), rest.data() + rest.size(), port);
      if (ec != std::errc() || p != rest.data() + rest.size() || port < 1 || port > 65535) throw std::invalid_argument("has a bad port in \"" + url + "\"");
      out.port = port;
    }
  } else if (const auto colon = rest.rfind(':'); colon != std::string::npos) {
    host = rest.substr(0, colon);
    const std::string port_text = rest.substr(colon + 1);
    int port = 0;
    const auto [p, ec] = std::from_chars(port_text.data(), port_text.data() + port_text.size(), port);
    if (port_text.empty() || ec != std::errc() || p != port_text.data() + port_text.size() || port < 1 || port > 65535) {
      throw std::invalid_argument("has a bad port (1..65535) in \"" + url + "\"");
    }
    out.port = port;
  }
  if (host.empty() || host.find_first_of("/@ ") != std::string::npos) throw std::invalid_argument("needs a host name or address, got \"" + url + "\"");
  out.host = host;
  return out;
}

MqttClient::MqttClient(MqttOptions options, std::function<void()> on_connect) : options_(std::move(options)), on_connect_(std::move(on_connect)) {
  EnsureLib();
  mosq_ = mosquitto_new(options_.client_id.c_str(), true, this);
  if (!mosq_) throw std::runtime_error("mqtt: cannot create the client (mosquitto_new)");
  mosquitto_int_option(mosq_, MOSQ_OPT_PROTOCOL_VERSION, MQTT_PROTOCOL_V311);
  mosquitto_connect_callback_set(mosq_, &MqttClient::OnConnect);
  mosquitto_disconnect_callback_set(mosq_, &MqttClient::OnDisconnect);
  mosquitto_message_callback_set(mosq_, &MqttClient::OnMessage);
  mosquitto_publish_callback_set(mosq_, &MqttClient::OnPublish);
  if (!options_.will_topic.empty()) {
    const int rc = mosquitto_will_set(mosq_, options_.will_topic.c_str(), static_cast<int>(options_.will_payload.size()), options_.will_payload.data(), 1, true);
    if (rc != MOSQ_ERR_SUCCESS) throw std::runtime_error(std::string("mqtt: cannot set the last will: ") + mosquitto_strerror(rc));
  }
  if (options_.username) {
    const int rc = mosquitto_username_pw_set(mosq_, options_.username->c_str(), options_.password ? options_.password->c_str() : nullptr);
    if (rc != MOSQ_ERR_SUCCESS) throw std::runtime_error(std::string("mqtt: credentials: ") + mosquitto_strerror(rc));
  }
  if (options_.broker.tls) {
    const int rc = mosquitto_tls_set(mosq_, options_.ca_file.empty() ? nullptr : options_.ca_file.c_str(), options_.ca_file.empty() ? "/etc/ssl/certs" : nullptr,
                                     options_.cert_file.empty() ? nullptr : options_.cert_file.c_str(),
                                     options_.key_file.empty() ? nullptr : options_.key_file.c_str(), nullptr);
    if (rc != MOSQ_ERR_SUCCESS) throw std::runtime_error(std::string("mqtt: TLS files: ") + mosquitto_strerror(rc));
  }
  mosquitto_reconnect_delay_set(mosq_, static_cast<unsigned>(options_.reconnect_min_s), static_cast<unsigned>(options_.reconnect_max_s), true);
}

MqttClient::~MqttClient() {
  if (started_) {
    mosquitto_disconnect(mosq_);
    mosquitto_loop_stop(mosq_, true);
  }
  mosquitto_destroy(mosq_);
}

void MqttClient::Start() {
  // connect_async fails at once only for a bad address; an unreachable broker
  // is retried by the network thread with the backoff above.
  const int rc = mosquitto_connect_async(mosq_, options_.broker.host.c_str(), options_.broker.port, options_.keepalive_s);
  if (rc != MOSQ_ERR_SUCCESS) {
    std::lock_guard lock(mutex_);
    stats_.last_error = std::string("connect: ") + (rc == MOSQ_ERR_ERRNO ? std::strerror(errno) : mosquitto_strerror(rc));
  }
  const int lrc = mosquitto_loop_start(mosq_);
  if (lrc != MOSQ_ERR_SUCCESS) throw std::runtime_error(std::string("mqtt: cannot start the network thread: ") + mosquitto_strerror(lrc));
  started_ = true;
  if (rc != MOSQ_ERR_SUCCESS) mosquitto_reconnect_async(mosq_);
}

void MqttClient::Stop(const std::string& final_topic, const std::string& final_payload) {
  if (!started_) return;
  bool connected = false;
  {
    std::lock_guard lock(mutex_);
    connected = stats_.connected;
  }
  if (connected && !final_topic.empty()) {
    int mid = 0;
    if (mosquitto_publish(mosq_, &mid, final_topic.c_str(), static_cast<int>(final_payload.size()), final_payload.data(), 1, true) == MOSQ_ERR_SUCCESS) {
      {
        std::lock_guard lock(mutex_);
        final_mid_ = mid;
      }
      for (int i = 0; i < 100; ++i) {  // up to 1 s for the broker's PUBACK
        {
          std::lock_guard lock(mutex_);
          if (final_published_) break;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
      }
    }
  }
  mosquitto_disconnect(mosq_);
  mosquitto_loop_stop(mosq_, true);
  started_ = false;
}

bool MqttClient::Publish(const std::string& topic, const std::string& payload, int qos, bool retain) {
  const int rc = mosquitto_publish(mosq_, nullptr, topic.c_str(), static_cast<int>(payload.size()), payload.data(), qos, retain);
  std::lock_guard lock(mutex_);
  if (rc == MOSQ_ERR_SUCCESS) {
    ++stats_.published;
    return true;
  }
  ++stats_.publish_failed;
  return false;
}

std::vector<MqttMessage> MqttClient::Drain() {
  std::lock_guard lock(mutex_);
  std::vector<MqttMessage> out(std::make_move_iterator(inbox_.begin()), std::make_move_iterator(inbox_.end()));
  inbox_.clear();
  return out;
}

MqttStats MqttClient::stats() const {
  std::lock_guard lock(mutex_);
  return stats_;
}

void MqttClient::OnConnect(mosquitto* m, void* self, int rc) {
  auto* c = static_cast<MqttClient*>(self);
  if (rc != 0) {
    std::lock_guard lock(c->mutex_);
    c->stats_.last_error = std::string("broker refused the connection: ") + mosquitto_connack_string(rc);
    return;
  }
  for (const std::string& topic : c->options_.subscriptions) mosquitto_subscribe(m, nullptr, topic.c_str(), 0);
  {
    std::lock_guard lock(c->mutex_);
    c->stats_.connected = true;
    ++c->stats_.connects;
    c->stats_.last_error.clear();
  }
  if (c->on_connect_) c->on_connect_();
}

void MqttClient::OnDisconnect(mosquitto*, void* self, int rc) {
  auto* c = static_cast<MqttClient*>(self);
  std::lock_guard lock(c->mutex_);
  if (c->stats_.connected) ++c->stats_.disconnects;
  c->stats_.connected = false;
  if (rc != 0) c->stats_.last_error = std::string("connection lost: ") + mosquitto_strerror(rc);
}

void MqttClient::OnMessage(mosquitto*, void* self, const mosquitto_message* msg) {
  auto* c = static_cast<MqttClient*>(self);
  std::lock_guard lock(c->mutex_);
  ++c->stats_.received;
  if (c->inbox_.size() >= c->options_.inbox_capacity) {
    ++c->stats_.dropped;
    return;
  }
  const std::size_t n = std::min(static_cast<std::size_t>(msg->payloadlen), c->options_.max_payload_bytes + 1);
  c->inbox_.push_back({msg->topic, std::string(static_cast<const char*>(msg->payload), n)});
}

void MqttClient::OnPublish(mosquitto*, void* self, int mid) {
  auto* c = static_cast<MqttClient*>(self);
  std::lock_guard lock(c->mutex_);
  if (mid == c->final_mid_) c->final_published_ = true;
}

}  // namespace mecanumd::server
