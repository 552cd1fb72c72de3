// The WebSocket: found through GET /api/v1/info (websocket_url), telemetry
// subscription, automatic reconnect with exponential backoff and jitter.
//
// Events (CustomEvent.detail): "state" {state, attempt, retry_ms, reason},
// "hello", "telemetry", "reply" (ack, pong and error messages).

const TELEMETRY_RATE_HZ = 50;
const BACKOFF_MIN_MS = 500;
const BACKOFF_MAX_MS = 8000;
const SILENCE_MS = 3000; // open but no telemetry this long: reconnect

export class Connection extends EventTarget {
  constructor(api) {
    super();
    this.api = api;
    this.ws = null;
    this.state = "connecting";
    this.attempt = 0;
    this.retryTimer = null;
    this.lastMessageAt = 0;
    this.received = 0;
    this.stopped = false;
    setInterval(() => this.checkSilence(), 1000);
  }

  start() {
    this.stopped = false;
    this.connect();
  }

  /** Sends a message if the socket is open; returns whether it was sent. */
  send(message) {
    if (!this.ws || this.ws.readyState !== WebSocket.OPEN) return false;
    this.ws.send(JSON.stringify(message));
    return true;
  }

  get open() { return this.state === "open"; }

  /** Drops the socket and reconnects at once (e.g. after a new token). */
  reconnectNow() {
    clearTimeout(this.retryTimer);
    this.attempt = 0;
    if (this.ws) {
      this.ws.onclose = null;
      this.ws.close();
      this.ws = null;
    }
    this.connect();
  }

  setState(state, extra = {}) {
    this.state = state;
    this.dispatchEvent(new CustomEvent("state", { detail: { state, attempt: this.attempt, ...extra } }));
  }

  async connect() {
    this.setState(this.attempt === 0 ? "connecting" : "reconnecting");
    const info = await this.api.get("/api/v1/info");
    if (!info.ok) {
      const reason = info.status === 401 ? "token required or refused" : info.error.message;
      this.scheduleRetry(info.status === 401 ? "refused" : "reconnecting", reason);
      return;
    }
    let url = info.data.websocket_url;
    if (this.api.token) url += `?token=${encodeURIComponent(this.api.token)}`;
    let ws;
    try {
      ws = new WebSocket(url);
    } catch (e) {
      this.scheduleRetry("reconnecting", e.message);
      return;
    }
    this.ws = ws;
    let opened = false;
    ws.onopen = () => {
      opened = true;
      this.lastMessageAt = performance.now();
      ws.send(JSON.stringify({ type: "subscribe", rate_hz: TELEMETRY_RATE_HZ, id: "subscribe" }));
    };
    ws.onmessage = (event) => this.onMessage(event.data);
    ws.onclose = (event) => {
      if (this.ws !== ws) return;
      this.ws = null;
      // A refused upgrade (bad token, foreign origin, too many clients) closes
      // before it opens; the browser does not tell why.
      const reason = opened ? `closed (${event.code}${event.reason ? " " + event.reason : ""})` : "the server refused the WebSocket (token, origin or client limit)";
      this.scheduleRetry(opened ? "reconnecting" : "refused", reason);
    };
  }

  scheduleRetry(state, reason) {
    if (this.stopped) return;
    const base = Math.min(BACKOFF_MAX_MS, BACKOFF_MIN_MS * 2 ** this.attempt);
    const retry_ms = Math.round(base * (0.75 + Math.random() * 0.5));
    this.attempt += 1;
    this.setState(state, { retry_ms, reason });
    clearTimeout(this.retryTimer);
    this.retryTimer = setTimeout(() => this.connect(), retry_ms);
  }

  onMessage(text) {
    this.lastMessageAt = performance.now();
    let m;
    try {
      m = JSON.parse(text);
    } catch {
      return;
    }
    if (m.type === "telemetry") {
      this.received += 1;
      this.dispatchEvent(new CustomEvent("telemetry", { detail: m }));
    } else if (m.type === "hello") {
      this.attempt = 0;
      this.hello = m;
      this.setState("open");
      this.dispatchEvent(new CustomEvent("hello", { detail: m }));
    } else {
      this.dispatchEvent(new CustomEvent("reply", { detail: m }));
    }
  }

  checkSilence() {
    if (this.ws && this.state === "open" && performance.now() - this.lastMessageAt > SILENCE_MS) {
      const ws = this.ws;
      this.ws = null;
      ws.onclose = null;
      ws.close();
      this.scheduleRetry("reconnecting", "no telemetry for 3 s");
    }
  }
}
