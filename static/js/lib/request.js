// The one request helper of the dashboard: JSON or NDJSON over fetch with the X-Flipflow header (and the
// API token once a 401 asked for it),
// one channel per logical request (a newer request aborts the superseded one), retry on 503 with
// Retry-After, and a serial queue for the heavy streams. URLs are the server's root-relative routes,
// resolved against the page's base (lib/url.js).

import { appURL } from './url.js';

export class ApiError extends Error {
  constructor(status, message, detail, retryAfterS = null, more = 0) {
    super(message);
    this.status = status;
    this.detail = detail || [];
    this.more = more; // problems beyond the body's detail list (the body's "more")
    this.retryAfterS = retryAfterS; // seconds from a Retry-After header (503 busy), else null
  }
}

export const isAbort = (err) => !!err && err.name === 'AbortError';

async function errorOf(resp) {
  let body = null;
  try { body = await resp.json(); } catch (_) { body = null; }
  const message = (body && body.message) || `${resp.status} ${resp.statusText}`;
  const retry = Number(resp.headers.get('retry-after'));
  return new ApiError(resp.status, message, body && body.detail, Number.isFinite(retry) && retry > 0 ? retry : null,
    (body && Number.isInteger(body.more) && body.more) || 0);
}

const TOKEN_KEY = 'flipflow-api-token';

/** every request says X-Flipflow: 1 (which no cross-site simple request can) and, once given, the API token */
function headersWith(extra) {
  const token = sessionStorage.getItem(TOKEN_KEY);
  return { 'x-flipflow': '1', ...extra, ...(token ? { authorization: `Bearer ${token}` } : {}) };
}

/** fetch with the dashboard's headers (POST bodies always JSON); on a 401 (the server has an API token) ask once, keep it for this tab, retry */
async function send(url, body, accept, signal) {
  const init = { signal };
  const headers = { accept };
  if (body !== undefined) {
    init.method = 'POST';
    headers['content-type'] = 'application/json';
    init.body = JSON.stringify(body);
  }
  const target = appURL(url);
  let resp = await fetch(target, { ...init, headers: headersWith(headers) });
  if (resp.status === 401 && !sessionStorage.getItem(TOKEN_KEY)) {
    const token = window.prompt('This flipflow server needs its API token:');
    if (token) {
      sessionStorage.setItem(TOKEN_KEY, token.trim());
      resp = await fetch(target, { ...init, headers: headersWith(headers) });
    }
  }
  if (!resp.ok) throw await errorOf(resp);
  return resp;
}

/** read an NDJSON body, onLine(obj) per line; a bare {error} line throws (a line with a kind reports its own) */
async function readNDJSON(resp, onLine) {
  const reader = resp.body.getReader();
  const decoder = new TextDecoder();
  let buf = '';
  const emit = (text) => {
    const obj = JSON.parse(text);
    if (obj.error && !obj.kind) throw new ApiError(422, obj.error, [{ field: 'scenario', reason: obj.error }]);
    onLine(obj);
  };
  for (;;) {
    const { value, done } = await reader.read();
    if (done) break;
    buf += decoder.decode(value, { stream: true });
    let nl;
    while ((nl = buf.indexOf('\n')) >= 0) {
      const line = buf.slice(0, nl).trim();
      buf = buf.slice(nl + 1);
      if (line) emit(line);
    }
  }
  if (buf.trim()) emit(buf.trim());
}

const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
const MAX_RETRIES = 8;

/**
 * One logical request stream (e.g. "solve", "sweep"): every run() aborts the one before.
 * run() resolves to the reply (the NDJSON lines go to onLine), or to undefined when a newer run or
 * abort() superseded it; errors other than aborts are thrown (ApiError with the field details).
 */
export class Channel {
  constructor(name) { this.name = name; this.seq = 0; this.ctrl = null; }

  abort() { if (this.ctrl) this.ctrl.abort(); this.ctrl = null; this.seq++; }

  /** a ticket for a request of this channel: current() tells whether its reply may still be drawn */
  ticket() {
    this.abort();
    const ctrl = new AbortController();
    this.ctrl = ctrl;
    const seq = this.seq;
    return { signal: ctrl.signal, current: () => seq === this.seq };
  }

  /**
   * opts: body (POST JSON; GET without), onLine (NDJSON stream), onWait(ms, attempt) while a 503 is retried,
   * retryAfter (true: wait as long as the server's Retry-After says; false: a short back-off)
   */
  async run(url, { body, onLine = null, onWait = null, retryAfter = false } = {}) {
    const tk = this.ticket();
    for (let attempt = 1; ; attempt++) {
      try {
        const resp = await send(url, body, onLine ? 'application/x-ndjson' : 'application/json', tk.signal);
        if (!onLine) {
          const value = await resp.json();
          return tk.current() ? value : undefined;
        }
        await readNDJSON(resp, (line) => { if (tk.current()) onLine(line); });
        return tk.current() ? true : undefined;
      } catch (err) {
        if (isAbort(err) || !tk.current()) return undefined;
        if (err.status !== 503 || attempt > MAX_RETRIES) throw err;
        const ms = retryAfter && err.retryAfterS ? err.retryAfterS * 1000 : 250 * attempt;
        if (onWait) onWait(ms, attempt);
        await sleep(ms);
        if (!tk.current()) return undefined;
      }
    }
  }
}

/** a one-off GET (no channel) */
export async function getJSON(url) {
  return (await send(url, undefined, 'application/json')).json();
}

/** a one-off POST (no channel, no retry) */
export async function postJSON(url, body) {
  return (await send(url, body, 'application/json')).json();
}

let heavyChain = Promise.resolve();
/** heavy requests run one at a time; a request superseded while it waits in the queue never starts */
export function enqueueHeavy(channel, run) {
  channel.abort();
  const gen = channel.seq;
  const p = heavyChain.then(() => (channel.seq === gen ? run() : null)).catch(() => {});
  heavyChain = p;
  return p;
}
