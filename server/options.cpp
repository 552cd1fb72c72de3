#include "server/options.hpp"

#include "core/config/config_json.hpp"

#include <arpa/inet.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace mecanumd::server {

namespace {

int ParsePort(const std::string& flag, const std::string& text) {
  int value = -1;
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (text.empty() || ec != std::errc() || ptr != text.data() + text.size() || value < 0 || value > 65535) {
    throw OptionsError(flag + ": must be a port number between 0 and 65535 (got \"" + text + "\")");
  }
  return value;
}

std::string ParseLogLevel(const std::string& text) {
  static constexpr std::array<const char*, 7> kLevels{"trace", "debug", "info", "warn", "error", "critical", "off"};
  for (const char* level : kLevels) {
    if (text == level) return text;
  }
  throw OptionsError("--log-level: must be one of trace, debug, info, warn, error, critical, off (got \"" + text + "\")");
}

std::string ParseAddress(const std::string& text) {
  in_addr v4{};
  in6_addr v6{};
  if (text == "localhost" || inet_pton(AF_INET, text.c_str(), &v4) == 1 || inet_pton(AF_INET6, text.c_str(), &v6) == 1) return text;
  throw OptionsError("--bind: must be an IPv4 or IPv6 address, or localhost (got \"" + text + "\")");
}

// Splits "a, b,c" into trimmed, non-empty items.
std::vector<std::string> SplitList(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    const auto first = item.find_first_not_of(" \t");
    if (first == std::string::npos) continue;
    const auto last = item.find_last_not_of(" \t");
    out.push_back(item.substr(first, last - first + 1));
  }
  return out;
}

void AddChecked(std::vector<std::string>& list, const std::vector<std::string>& items, const std::string& where,
                std::string (*rule)(const std::string&)) {
  for (const auto& item : items) {
    if (const std::string broken = rule(item); !broken.empty()) {
      throw OptionsError(where + ": \"" + item + "\" " + broken);
    }
    if (std::find(list.begin(), list.end(), item) == list.end()) list.push_back(item);
  }
}

std::string ReadTokenFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw OptionsError(std::string(kTokenFileEnvVar) + ": cannot read the token file \"" + path + "\"");
  std::stringstream content;
  content << in.rdbuf();
  std::string token = content.str();
  while (!token.empty() && (token.back() == '\n' || token.back() == '\r' || token.back() == ' ')) token.pop_back();
  if (token.empty()) throw OptionsError(std::string(kTokenFileEnvVar) + ": the token file \"" + path + "\" is empty");
  if (token.find_first_of("\r\n") != std::string::npos) {
    throw OptionsError(std::string(kTokenFileEnvVar) + ": the token file \"" + path + "\" must hold one line");
  }
  return token;
}

std::optional<std::string> Env(const char* name) {
  const char* value = std::getenv(name);
  if (value == nullptr) return std::nullopt;
  return std::string(value);
}

}  // namespace

Environment ReadEnvironment() {
  Environment env;
  env.token = Env(kTokenEnvVar);
  env.token_file = Env(kTokenFileEnvVar);
  env.allowed_hosts = Env(kAllowedHostsEnvVar);
  env.allowed_origins = Env(kAllowedOriginsEnvVar);
  env.mqtt_password = Env(kMqttPasswordEnvVar);
  return env;
}

std::string Usage() {
  return "usage: mecanumd [--config FILE] [--bind ADDR] [--port N] [--ws-port N] [--log-level LEVEL]\n"
         "                [--allowed-host NAME]... [--allowed-origin ORIGIN]... [--allow-remote-without-token]\n"
         "                [--fleet] [--mqtt-broker URL] [--mqtt-client-id ID] [--vda-interface NAME]\n"
         "                [--vda-manufacturer NAME] [--vda-serial NAME] [--vda-map ID] [--can-fd N]\n"
         "\n"
         "  --config FILE     robot config (default config/paper_mecanum.json: simulated drive)\n"
         "  --bind ADDR       listen address for HTTP and WebSocket (default 127.0.0.1)\n"
         "  --port N          HTTP port (default 8080; 0 picks a free port)\n"
         "  --ws-port N       WebSocket port (default 8081; 0 picks a free port)\n"
         "  --log-level L     trace, debug (logs every request), info, warn, error, critical, off\n"
         "  --allowed-host NAME\n"
         "                    also answer to this host name (besides IP addresses, localhost and the\n"
         "                    machine's names); repeatable; the guard against DNS rebinding\n"
         "  --allowed-origin ORIGIN\n"
         "                    also let web pages from ORIGIN (http[s]://HOST[:PORT]) send commands and\n"
         "                    open the WebSocket; repeatable\n"
         "  --allow-remote-without-token\n"
         "                    permit a non-loopback --bind without an API token\n"
         "  --fleet           enable VDA 5050 over MQTT (the config's \"fleet\" section; docs/fleet.md)\n"
         "  --mqtt-broker URL mqtt://HOST[:PORT] or mqtts://HOST[:PORT] (fleet.broker)\n"
         "  --mqtt-client-id ID\n"
         "  --vda-interface NAME, --vda-manufacturer NAME, --vda-serial NAME\n"
         "                    topic levels {interface}/v2/{manufacturer}/{serial}/... (A-Z a-z 0-9 _ . : -)\n"
         "  --vda-map ID      the map the robot's odometry frame is (node mapId must match)\n"
         "  --can-fd N        the socketcan drive uses the inherited descriptor N instead of opening\n"
         "                    drive.socketcan.interface: a bound PF_CAN socket from a privileged\n"
         "                    launcher, or a frame socketpair end (docs/socketcan.md)\n"
         "  --help, --version\n"
         "\n"
         "The API token is read from the environment variable MECANUMD_TOKEN, else from\n"
         "the file named by MECANUMD_TOKEN_FILE (a mounted secret), else from the config\n"
         "(server.token). MECANUMD_ALLOWED_HOSTS and MECANUMD_ALLOWED_ORIGINS (comma-\n"
         "separated) add to server.allowed_hosts and server.allowed_origins, as the\n"
         "flags do. MECANUMD_MQTT_PASSWORD is the fleet broker's password. Flags override the config file.\n"
         "The start-up line \"listening http=ADDR:PORT ws=ADDR:PORT\" gives the bound ports.\n";
}

Options ParseOptions(const std::vector<std::string>& args) {
  Options o;
  for (std::size_t i = 0; i < args.size(); ++i) {
    std::string flag = args[i];
    std::optional<std::string> inline_value;
    if (const auto eq = flag.find('='); flag.rfind("--", 0) == 0 && eq != std::string::npos) {
      inline_value = flag.substr(eq + 1);
      flag = flag.substr(0, eq);
    }
    const auto value = [&]() -> std::string {
      if (inline_value) return *inline_value;
      if (i + 1 >= args.size()) throw OptionsError(flag + ": needs a value");
      return args[++i];
    };
    const auto no_value = [&] {
      if (inline_value) throw OptionsError(flag + ": takes no value");
    };
    if (flag == "--config") o.config_path = value();
    else if (flag == "--bind") o.bind = ParseAddress(value());
    else if (flag == "--port") o.port = ParsePort(flag, value());
    else if (flag == "--ws-port") o.ws_port = ParsePort(flag, value());
    else if (flag == "--log-level") o.log_level = ParseLogLevel(value());
    else if (flag == "--allowed-host") {
      const std::string host = value();
      if (const std::string broken = AllowedHostRule(host); !broken.empty()) throw OptionsError(flag + ": \"" + host + "\" " + broken);
      o.allowed_hosts.push_back(host);
    } else if (flag == "--allowed-origin") {
      const std::string origin = value();
      if (const std::string broken = AllowedOriginRule(origin); !broken.empty()) throw OptionsError(flag + ": \"" + origin + "\" " + broken);
      o.allowed_origins.push_back(origin);
    }
    else if (flag == "--allow-remote-without-token") { no_value(); o.allow_remote_without_token = true; }
    else if (flag == "--fleet") { no_value(); o.fleet = true; }
    else if (flag == "--mqtt-broker") {
      o.mqtt_broker = value();
      if (o.mqtt_broker->rfind("mqtt://", 0) != 0 && o.mqtt_broker->rfind("mqtts://", 0) != 0) {
        throw OptionsError(flag + ": must be mqtt://HOST[:PORT] or mqtts://HOST[:PORT] (got \"" + *o.mqtt_broker + "\")");
      }
    }
    else if (flag == "--mqtt-client-id") o.mqtt_client_id = value();
    else if (flag == "--vda-interface" || flag == "--vda-manufacturer" || flag == "--vda-serial") {
      const std::string v = value();
      if (const std::string broken = VdaTopicLevelRule(v); !broken.empty()) throw OptionsError(flag + ": \"" + v + "\" " + broken);
      (flag == "--vda-interface" ? o.vda_interface : flag == "--vda-manufacturer" ? o.vda_manufacturer : o.vda_serial) = v;
    }
    else if (flag == "--vda-map") {
      o.vda_map = value();
      if (o.vda_map->empty() || o.vda_map->size() > 128) throw OptionsError(flag + ": must be 1 to 128 characters");
    }
    else if (flag == "--can-fd") {
      const std::string v = value();
      int fd = -1;
      const auto [end, ec] = std::from_chars(v.data(), v.data() + v.size(), fd);
      if (ec != std::errc{} || end != v.data() + v.size() || fd < 3) {
        throw OptionsError(flag + ": must be an open descriptor number >= 3 (got \"" + v + "\")");
      }
      o.can_fd = fd;
    }
    else if (flag == "--help" || flag == "-h") { no_value(); o.help = true; }
    else if (flag == "--version") { no_value(); o.version = true; }
    else throw OptionsError("unknown option \"" + flag + "\" (see --help)");
    if (o.config_path.empty()) throw OptionsError("--config: must not be empty");
  }
  return o;
}

std::optional<std::string> FleetPassword(const FleetSettings& fleet, const Environment& env) {
  if (env.mqtt_password && !env.mqtt_password->empty()) return env.mqtt_password;
  if (!fleet.password_file) return std::nullopt;
  std::ifstream in(*fleet.password_file);
  if (!in) throw OptionsError("fleet.password_file: cannot read \"" + *fleet.password_file + "\"");
  std::string line;
  std::getline(in, line);
  while (!line.empty() && (line.back() == '\r' || line.back() == ' ')) line.pop_back();
  if (line.empty()) throw OptionsError("fleet.password_file: \"" + *fleet.password_file + "\" is empty");
  return line;
}

bool IsLoopback(const std::string& address) {
  if (address == "localhost" || address == "::1") return true;
  in_addr v4{};
  if (inet_pton(AF_INET, address.c_str(), &v4) == 1) return (ntohl(v4.s_addr) >> 24) == 127;
  return false;
}

RobotConfig ApplyOptions(RobotConfig config, const Options& o, const Environment& env) {
  if (o.bind) config.server.bind = *o.bind;
  if (o.port) config.server.port = *o.port;
  if (o.ws_port) config.server.ws_port = *o.ws_port;
  if (o.log_level) config.server.log_level = *o.log_level;
  if (o.allow_remote_without_token) config.server.allow_remote_without_token = true;
  if (env.token && !env.token->empty()) {
    config.server.token = *env.token;
  } else if (env.token_file && !env.token_file->empty()) {
    config.server.token = ReadTokenFile(*env.token_file);
  }
  AddChecked(config.server.allowed_hosts, o.allowed_hosts, "--allowed-host", AllowedHostRule);
  AddChecked(config.server.allowed_origins, o.allowed_origins, "--allowed-origin", AllowedOriginRule);
  if (env.allowed_hosts) AddChecked(config.server.allowed_hosts, SplitList(*env.allowed_hosts), kAllowedHostsEnvVar, AllowedHostRule);
  if (env.allowed_origins) {
    AddChecked(config.server.allowed_origins, SplitList(*env.allowed_origins), kAllowedOriginsEnvVar, AllowedOriginRule);
  }

  if (o.fleet) config.fleet.enabled = true;
  if (o.mqtt_broker) config.fleet.broker = *o.mqtt_broker;
  if (o.mqtt_client_id) config.fleet.client_id = *o.mqtt_client_id;
  if (o.vda_interface) config.fleet.interface_name = *o.vda_interface;
  if (o.vda_manufacturer) config.fleet.manufacturer = *o.vda_manufacturer;
  if (o.vda_serial) config.fleet.serial_number = *o.vda_serial;
  if (o.vda_map) config.fleet.map_id = *o.vda_map;

  if (config.server.port != 0 && config.server.port == config.server.ws_port) {
    throw OptionsError("the HTTP and WebSocket ports must differ (both " + std::to_string(config.server.port) + "); see --port and --ws-port");
  }
  if (!IsLoopback(config.server.bind) && !config.server.token && !config.server.allow_remote_without_token) {
    throw OptionsError("refusing to listen on " + config.server.bind +
                       " without an API token: anyone on the network could drive the robot. Set MECANUMD_TOKEN "
                       "(or server.token; in a container: run -e MECANUMD_TOKEN=..., or mount a file holding the token "
                       "and set MECANUMD_TOKEN_FILE to its path), or pass --allow-remote-without-token");
  }
  return config;
}

}  // namespace mecanumd::server
