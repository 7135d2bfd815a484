// An administration action and its outcome in words on a panel's status line: what was done, or
// why the server refused it and what to do about that. Every admin panel reports this way.

import { requestJson, storedToken } from './api.js';

// What the user should do about a refused request.
export function adviceFor(status) {
  if (status === 401) return 'enter an admin token above (create one with: uwbfuse token create --role admin --db DB)';
  if (status === 403) return 'this token may only read: use a token with the admin role';
  if (status === 409) return "the server's state does not allow this now (see the message)";
  if (status === 400) return 'correct the value named in the message';
  if (status === 413) return 'choose a smaller file (a floor plan may be at most 20 MiB)';
  if (status === 415) return 'choose a PNG, JPEG or SVG file';
  return 'check that the server is running';
}

export class ActionReport {
  constructor(statusEl) {
    this.statusEl = statusEl;
    this.log = []; // outcomes, newest last (tests read it), the last 50
  }

  report(action, ok, text, status = 0) {
    this.#show(action, ok, text, status,
      ok ? `${action}: ${text}` : `${action} refused${status ? ` (HTTP ${status})` : ''}: ${text} \u2014 ${adviceFor(status)}.`);
  }

  // Refused here, before any request (a field left empty): the text says what to do.
  refuse(action, text) {
    this.#show(action, false, text, 0, `${action} refused: ${text}.`);
  }

  #show(action, ok, text, status, line) {
    this.log.push({ action, ok, status, text });
    if (this.log.length > 50) this.log.shift();
    const s = this.statusEl;
    s.textContent = line;
    s.dataset.ok = ok ? 'true' : 'false';
    s.dataset.status = String(status);
  }

  // The request with the tab's token; a refusal is reported here. {ok, r} or {ok: false, error}.
  async send(action, method, path, body) {
    try {
      return { ok: true, r: await requestJson(method, path, { token: storedToken(), body, timeoutMs: 8000 }) };
    } catch (e) {
      this.report(action, false, e.message, e.status);
      return { ok: false, error: e };
    }
  }
}
