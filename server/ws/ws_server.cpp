// Skeleton: the full Beast implementation follows.
#include "server/ws/ws_server.hpp"

#include <utility>

namespace mecanumd::server {

struct WsServer::Impl {
  WsServerOptions options;
  ControlLoop& loop;
  CommandService& commands;
  ConfigStore& config;
};

WsServer::WsServer(WsServerOptions options, ControlLoop& loop, CommandService& commands, ConfigStore& config)
    : impl_(std::make_unique<Impl>(Impl{std::move(options), loop, commands, config})) {}
WsServer::~WsServer() = default;
void WsServer::Start() {}
void WsServer::Stop() {}
int WsServer::port() const { return impl_->options.port; }
WsStats WsServer::stats() const { return {}; }

}  // namespace mecanumd::server
