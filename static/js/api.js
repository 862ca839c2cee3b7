// HTTP helpers for the flipflow API: JSON calls with field errors, NDJSON streams, cancellation.

export class ApiError extends Error {
  constructor(status, message, detail, retryAfterS = null) {
    super(message);
    this.status = status;
    this.detail = detail || [];
    this.retryAfterS = retryAfterS; // seconds from a Retry-After header (503 busy), else null
  }
}

async function errorOf(resp) {
  let body = null;
  try { body = await resp.json(); } catch (_) { /* not JSON */ }
  const message = (body && body.message) || `${resp.status} ${resp.statusText}`;
  const retry = Number(resp.headers.get('retry-after'));
  return new ApiError(resp.status, message, body && body.detail, Number.isFinite(retry) && retry > 0 ? retry : null);
}

const TOKEN_KEY = 'flipflow-api-token';

/** every request says X-Flipflow: 1 (which no cross-site simple request can) and, once given, the API token */
function headersWith(extra) {
  const token = sessionStorage.getItem(TOKEN_KEY);
  return { 'x-flipflow': '1', ...extra, ...(token ? { authorization: `Bearer ${token}` } : {}) };
}

/** fetch; on a 401 (the server has FLIPFLOW_API_TOKEN) ask once for the token, keep it for this tab, retry */
async function send(url, init) {
  const resp = await fetch(url, { ...init, headers: headersWith(init.headers) });
  if (resp.status !== 401 || sessionStorage.getItem(TOKEN_KEY)) return resp;
  const token = window.prompt('This flipflow server needs its API token:');
  if (!token) return resp;
  sessionStorage.setItem(TOKEN_KEY, token.trim());
  return fetch(url, { ...init, headers: headersWith(init.headers) });
}

export async function getJSON(url, signal) {
  const resp = await send(url, { signal, headers: { accept: 'application/json' } });
  if (!resp.ok) throw await errorOf(resp);
  return resp.json();
}

export async function postJSON(url, body, signal) {
  const resp = await send(url, {
    method: 'POST', signal,
    headers: { 'content-type': 'application/json', accept: 'application/json' },
    body: JSON.stringify(body),
  });
  if (!resp.ok) throw await errorOf(resp);
  return resp.json();
}

/** read an NDJSON response body, calling onLine(obj) per line; a bare {error} line throws (a line with a kind reports its own) */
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
  const rest = buf.trim();
  if (rest) emit(rest);
}

/** POST and call onLine(obj) for every NDJSON line as it arrives; resolves when the stream ends. */
export async function postNDJSON(url, body, onLine, signal) {
  const resp = await send(url, {
    method: 'POST', signal,
    headers: { 'content-type': 'application/json', accept: 'application/x-ndjson' },
    body: JSON.stringify(body),
  });
  if (!resp.ok) throw await errorOf(resp);
  await readNDJSON(resp, onLine);
}

/** GET an NDJSON stream (e.g. a study's progress), calling onLine(obj) per line. */
export async function getNDJSON(url, onLine, signal) {
  const resp = await send(url, { signal, headers: { accept: 'application/x-ndjson' } });
  if (!resp.ok) throw await errorOf(resp);
  await readNDJSON(resp, onLine);
}

/**
 * One logical channel (e.g. "solve", "sweep"): every start() aborts the previous request
 * and returns a ticket; ticket.current() tells whether a reply may still be drawn.
 */
export class Channel {
  constructor() { this.seq = 0; this.ctrl = null; }
  start() {
    if (this.ctrl) this.ctrl.abort();
    const ctrl = new AbortController();
    this.ctrl = ctrl;
    const seq = ++this.seq;
    return { seq, signal: ctrl.signal, current: () => seq === this.seq };
  }
  abort() { if (this.ctrl) this.ctrl.abort(); this.ctrl = null; this.seq++; }
}

export const isAbort = (err) => err && (err.name === 'AbortError');
