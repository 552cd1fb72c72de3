// REST client: same origin as the page, the session's token on every request.

const TOKEN_KEY = "mecanumd.token";

export class Api {
  constructor() {
    this.token = sessionStorage.getItem(TOKEN_KEY);
  }

  setToken(token) {
    this.token = token || null;
    if (this.token) sessionStorage.setItem(TOKEN_KEY, this.token);
    else sessionStorage.removeItem(TOKEN_KEY);
  }

  /**
   * One request. Resolves to {ok, status, data, error}: `error` is the server's
   * {code, field, message}, or a network error with code "network". Never throws.
   */
  async request(method, path, body) {
    const headers = {};
    if (this.token) headers.Authorization = `Bearer ${this.token}`;
    const init = { method, headers, cache: "no-store" };
    if (body !== undefined) {
      headers["Content-Type"] = "application/json";
      init.body = JSON.stringify(body);
    }
    let res;
    try {
      res = await fetch(path, init);
    } catch (e) {
      return { ok: false, status: 0, data: null, error: { code: "network", field: null, message: `No answer from the server (${e.message}).` } };
    }
    let data = null;
    try {
      data = await res.json();
    } catch {
      data = null;
    }
    const error = res.ok ? null : (data && data.error) || { code: `http_${res.status}`, field: null, message: `HTTP ${res.status}` };
    return { ok: res.ok, status: res.status, data, error };
  }

  get(path) { return this.request("GET", path); }
  post(path, body) { return this.request("POST", path, body); }
  patch(path, body) { return this.request("PATCH", path, body); }
  del(path) { return this.request("DELETE", path); }
}
