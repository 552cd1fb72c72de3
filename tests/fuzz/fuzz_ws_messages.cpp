// libFuzzer target: the WebSocket message handler (ws::Protocol::HandleText)
// with a real CommandService on a control loop in stepping mode.
//
// Input: records separated by NUL bytes, one text message each; a record's
// first byte chooses the client (bits 0-1: source 1..4) and whether its
// command budget is spent (bit 2), the rest is the message. The loop steps
// after each message.
//
// Asserts: HandleText never throws; every reply is valid JSON, an object with
// a string "type" among the protocol's; an error reply has a code and a
// message and echoes a valid id; any other reply echoes the message's id (null
// when it had none; ping, plan and motion are always answered, an ack only to
// a message with an id); a message with no reply was a success; with
// the budget spent only "stop" and "estop" are executed, everything else is
// "rate_limited"; an answered e-stop is latched.

#include "server/request_json.hpp"
#include "server/ws/ws_protocol.hpp"
#include "tests/fuzz/fuzz_support.hpp"

#include <set>

namespace {

using mecanumd::fuzz::Rig;
using nlohmann::json;
namespace ws = mecanumd::server::ws;

// The message as the protocol would read it, or null when it is not a JSON object.
json ParsedMessage(std::string_view text) {
  try {
    json j = mecanumd::server::ParseBody(text);
    return j.is_object() ? j : json(nullptr);
  } catch (const mecanumd::server::RequestError&) {
    return nullptr;
  }
}

void HandleRecord(Rig& rig, const ws::Protocol& protocol, std::string_view record) {
  if (record.empty()) return;
  const auto control = static_cast<std::uint8_t>(record[0]);
  const mecanumd::SourceId source = 1 + (control & 0x3u);
  const bool within_budget = (control & 0x4u) == 0;
  const std::string_view text = record.substr(1);

  ws::Outcome out;
  try {
    out = protocol.HandleText(text, source, within_budget);
  } catch (const std::exception& e) {
    FUZZ_CHECK(false, std::string("HandleText threw: ") + e.what());
  }

  const json msg = ParsedMessage(text);
  const std::string type = msg.is_object() && msg.contains("type") && msg["type"].is_string() ? msg["type"].get<std::string>() : "";

  if (!out.reply) {
    // Silence only for a success without an id (subscribe, motion, stop, ...).
    FUZZ_CHECK(msg.is_object() && (!msg.contains("id") || msg["id"].is_null()), "no reply to a message with an id or an invalid one");
    FUZZ_CHECK(type != "ping" && type != "plan" && type != "motion", "no reply to " + type);
    FUZZ_CHECK(within_budget || type == "stop" || type == "estop", "over budget but executed: " + type);
  } else {
    const json reply = json::parse(*out.reply, nullptr, /*allow_exceptions=*/false);
    FUZZ_CHECK(!reply.is_discarded() && reply.is_object(), "reply is not a JSON object: " + *out.reply);
    FUZZ_CHECK(reply.contains("type") && reply["type"].is_string(), "reply without a type: " + *out.reply);
    // ping, plan and motion are always answered (with id null when the message had none).
    static const std::set<std::string> kTypes{"ack", "pong", "plan", "motion", "error"};
    const std::string reply_type = reply["type"].get<std::string>();
    FUZZ_CHECK(kTypes.count(reply_type) == 1, "reply type " + reply_type);
    FUZZ_CHECK(reply.contains("id"), "reply without an id: " + *out.reply);
    if (reply_type == "error") {
      FUZZ_CHECK(reply.contains("code") && reply["code"].is_string() && !reply["code"].get<std::string>().empty(), "error without a code");
      FUZZ_CHECK(reply.contains("message") && reply["message"].is_string() && !reply["message"].get<std::string>().empty(),
                 "error without a message");
      FUZZ_CHECK(out.subscription == ws::SubscriptionChange::kNone && !out.motion_accepted, "an error reply with effects");
    } else {
      FUZZ_CHECK(within_budget || type == "stop" || type == "estop", "over budget but acknowledged: " + type);
      const json sent_id = msg.is_object() ? msg.value("id", json(nullptr)) : json(nullptr);
      FUZZ_CHECK(msg.is_object() && reply["id"] == sent_id, "reply id differs from the message's: " + *out.reply);
      if (reply_type == "ack") FUZZ_CHECK(!sent_id.is_null(), "ack to a message without an id: " + *out.reply);
      if (reply_type != "ack") FUZZ_CHECK(type == reply_type || (reply_type == "pong" && type == "ping"), reply_type + " for " + type);
    }
    if (!within_budget && type != "stop" && type != "estop") {
      FUZZ_CHECK(reply_type == "error", "over budget but not refused: " + type);
    }
  }
  if (out.subscription == ws::SubscriptionChange::kSubscribe) {
    FUZZ_CHECK(out.rate_hz >= ws::kMinSubscribeRate_hz && out.rate_hz <= protocol.max_rate_hz(), "subscribe rate " + std::to_string(out.rate_hz));
  }
  if (out.motion_accepted) FUZZ_CHECK(!rig.loop.estop_latched(), "motion accepted while e-stopped");
  const bool answered_ok = !out.reply || json::parse(*out.reply, nullptr, false).value("type", "") != "error";
  if (type == "estop" && answered_ok) FUZZ_CHECK(rig.loop.estop_latched(), "e-stop answered but not latched");
  rig.Step();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Rig& rig = Rig::Shared();
  const ws::Protocol protocol(rig.commands, std::min(ws::kMaxSubscribeRate_hz, rig.loop.rate_hz()));
  for (std::string_view record : mecanumd::fuzz::SplitRecords(data, size)) HandleRecord(rig, protocol, record);
  return 0;
}
