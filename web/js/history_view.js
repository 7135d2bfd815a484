// History: pick a stored run or a time range, load its fixes over REST (keyset cursor, page by
// page, with progress), and play them back on a plan of their own: play, pause, step one fix,
// speed, and a time slider. The CSV link always carries the same filter as the selection, and
// the file is named by it (download_name.js).
//
// The playback clock is the server's wall-clock stamp `ts` (ms), so a time range spanning runs
// plays in the order things happened; the readout also gives the run clock t of the last fix.

import { localStamp, zoneName } from './time_zone.js';
import { api, fetchAllFixes, fixesCsvUrl } from './api.js';
import { fixesCsvName } from './download_name.js';
import { saveCsv } from './csv_download.js';
import { FixState, parseFix } from './fix_state.js';
import { PlanView } from './plan_view.js';
import { count, seconds, fixed } from './format.js';
import { upperBound, stepTime } from './history_view_math.js';

export const MAX_FIXES = 200000; // loaded at most; the user is told when a selection is larger
const TICK_MS = 50;              // playback timer period


// epoch ms from an <input type="datetime-local"> value (the browser's local zone), or null.
function localInputToMs(v) {
  if (!v) return null;
  const ms = new Date(v).getTime();
  return Number.isFinite(ms) ? ms : null;
}

export class HistoryView {
  constructor(el) {
    this.el = el; // {form, run, from, to, tag, source, load, status, csv, plan, play, stepBack, stepFwd, speed, slider, clock}
    this.state = new FixState();
    this.plan = new PlanView(el.plan, this.state, { staleAfterS: Infinity, onHover: el.onHover || (() => {}) });
    this.fixes = [];  // parsed, ordered by ts
    this.index = 0;   // fixes[0..index) are applied to the state
    this.cursor = 0;  // playback time, epoch ms
    this.playing = false;
    this.timer = null;
    this.lastTick = 0;
    this.loadGen = 0;
    this.filter = {};
    this.runStarts = new Map(); // run id (string) -> started_ts, for the download's name
    // From/To are datetime-local fields: say which zone they are in, by name.
    for (const z of el.zoneLabels || []) z.textContent = `(${zoneName()})`;

    el.form.addEventListener('submit', (ev) => { ev.preventDefault(); this.load(); });
    el.form.addEventListener('input', () => this.#updateCsvLink());
    el.csv.addEventListener('click', (ev) => { ev.preventDefault(); this.#downloadCsv(); });
    el.play.addEventListener('click', () => (this.playing ? this.pause() : this.play()));
    el.stepBack.addEventListener('click', () => this.step(-1));
    el.stepFwd.addEventListener('click', () => this.step(1));
    el.slider.addEventListener('input', () => { this.pause(); this.seek(this.t0 + Number(el.slider.value)); });
    // The slider counts milliseconds, so its own arrow keys would move 1 ms: arrows step one fix,
    // Page Up / Page Down 10 s, as a user of a player expects.
    el.slider.addEventListener('keydown', (ev) => {
      const by = { ArrowLeft: -1, ArrowDown: -1, ArrowRight: 1, ArrowUp: 1 }[ev.key];
      const page = { PageDown: -10000, PageUp: 10000 }[ev.key];
      if (by === undefined && page === undefined) return;
      ev.preventDefault();
      this.pause();
      if (by !== undefined) this.step(by);
      else this.seek(Math.min(this.t1, Math.max(this.t0, this.cursor + page)));
    });
    this.#setControls(false);
    this.#updateCsvLink();
  }

  get t0() { return this.fixes.length ? this.fixes[0].ts : 0; }
  get t1() { return this.fixes.length ? this.fixes[this.fixes.length - 1].ts : 0; }

  setGeometry(g) { this.plan.setGeometry(g); }

  async refreshRuns() {
    const sel = this.el.run;
    try {
      const runs = await api.runs();
      const keep = sel.value;
      sel.replaceChildren(new Option('time range below', ''));
      this.runStarts = new Map(runs.map((r) => [String(r.id), r.started_ts]));
      for (const r of runs.slice().reverse()) {
        const when = localStamp(r.started_ts);
        sel.append(new Option(`run ${r.id}: ${r.name} (${when}${r.stopped_ts ? '' : ', going'})`, String(r.id)));
      }
      if ([...sel.options].some((o) => o.value === keep)) sel.value = keep;
      else if (runs.length) sel.value = String(runs[runs.length - 1].id);
      this.#updateCsvLink();
    } catch (e) {
      this.#status(`Could not list runs: ${e.message}`, true);
    }
  }

  #filterFromForm() {
    const el = this.el;
    const f = {};
    if (el.run.value) f.run = el.run.value;
    const from = localInputToMs(el.from.value), to = localInputToMs(el.to.value);
    if (from !== null) f.from = from;
    if (to !== null) f.to = to;
    if (el.tag.value.trim()) f.tag = el.tag.value.trim();
    if (el.source.value) f.source = el.source.value;
    return f;
  }

  #updateCsvLink() {
    const f = this.#filterFromForm();
    this.el.csv.href = fixesCsvUrl(f);
    this.el.csv.download = fixesCsvName(f, { runStart: f.run ? this.runStarts.get(f.run) : null });
  }

  // Saved under the link's name (csv_download.js says why the page fetches it itself).
  async #downloadCsv() {
    this.#updateCsvLink();
    const name = this.el.csv.download;
    this.#status(`Downloading ${name}…`);
    try {
      const bytes = await saveCsv(this.el.csv.getAttribute('href'), name,
        (n) => this.#status(`Downloading ${name}… ${fixed(n / 1e6, 1)} MB`));
      this.#status(`Saved ${name} (${fixed(bytes / 1e6, 1)} MB).`);
    } catch (e) {
      this.#status(`Could not download ${name}: ${e.message}`, true);
    }
  }

  #status(text, error = false) {
    this.el.status.textContent = text;
    this.el.status.classList.toggle('warn', error);
  }

  #setControls(on) {
    for (const b of [this.el.play, this.el.stepBack, this.el.stepFwd, this.el.slider]) b.disabled = !on;
  }

  async load() {
    const gen = ++this.loadGen;
    this.pause();
    this.filter = this.#filterFromForm();
    if (!this.filter.run && this.filter.from === undefined && this.filter.to === undefined) {
      this.#status('Pick a run, or give a start or end time for the range.', true);
      return;
    }
    this.#status('Loading fixes\u2026');
    this.el.load.disabled = true;
    try {
      const { fixes, truncated } = await fetchAllFixes(this.filter, {
        max: MAX_FIXES, cancelled: () => gen !== this.loadGen,
        onProgress: (n) => this.#status(`Loading fixes\u2026 ${count(n)} so far`),
      });
      if (gen !== this.loadGen) return;
      this.fixes = fixes.map(parseFix).filter((f) => f && f.ts !== null);
      this.#status(this.fixes.length === 0 ? 'No stored fixes match this selection.' :
        `${count(this.fixes.length)} fixes, ${seconds((this.t1 - this.t0) / 1000)} of wall-clock time` +
        (truncated ? ` (only the first ${count(MAX_FIXES)}: narrow the selection or download the CSV for all)` : ''));
      this.el.slider.max = String(Math.max(0, this.t1 - this.t0));
      this.el.slider.step = '1';
      this.#setControls(this.fixes.length > 0);
      this.seek(this.t0);
    } catch (e) {
      if (gen === this.loadGen) this.#status(`Could not load fixes: ${e.message}`, true);
    } finally {
      if (gen === this.loadGen) this.el.load.disabled = false;
    }
  }

  // Shows the state at playback time t: forward by applying fixes, backward by rebuilding.
  seek(t) {
    const target = Math.min(this.t1, Math.max(this.t0, t));
    const idx = upperBound(this.fixes, target);
    if (idx < this.index) {
      this.state.clear();
      this.index = 0;
      // Only the trail window before the target matters: start there, not at the beginning.
      let start = idx;
      while (start > 0 && (target - this.fixes[start - 1].ts) / 1000 <= this.state.trailWindowS * 4) start -= 1;
      this.index = start;
    }
    for (; this.index < idx; this.index++) this.state.accept(this.fixes[this.index]);
    this.cursor = target;
    this.plan.invalidate();
    this.#renderClock();
  }

  step(dir) {
    this.pause();
    if (!this.fixes.length) return;
    this.seek(stepTime(this.fixes, this.index, dir));
  }

  play() {
    if (!this.fixes.length) return;
    if (this.cursor >= this.t1) this.seek(this.t0);
    this.playing = true;
    this.lastTick = performance.now();
    this.el.play.textContent = 'Pause';
    this.el.play.setAttribute('aria-pressed', 'true');
    this.timer = setInterval(() => {
      const now = performance.now();
      const speed = Number(this.el.speed.value) || 1;
      this.seek(this.cursor + (now - this.lastTick) * speed);
      this.lastTick = now;
      if (this.cursor >= this.t1) this.pause();
    }, TICK_MS);
  }

  pause() {
    clearInterval(this.timer);
    this.timer = null;
    this.playing = false;
    this.el.play.textContent = 'Play';
    this.el.play.setAttribute('aria-pressed', 'false');
  }

  #renderClock() {
    this.el.slider.value = String(Math.round(this.cursor - this.t0));
    const last = this.index > 0 ? this.fixes[this.index - 1] : null;
    const text = this.fixes.length
      ? `${seconds((this.cursor - this.t0) / 1000)} of ${seconds((this.t1 - this.t0) / 1000)} · ` +
        `fix ${count(this.index)} of ${count(this.fixes.length)}` +
        (last ? ` · run ${last.run}, t = ${fixed(last.t, 2)} s · ${localStamp(last.ts, { ms: true })}` : '')
      : '\u2013';
    this.el.clock.textContent = text;
    this.el.slider.setAttribute('aria-valuetext', text);
  }

  snapshot() {
    return { loaded: this.fixes.length, index: this.index, cursor: this.cursor, t0: this.t0, t1: this.t1,
      playing: this.playing, lastFix: this.state.lastFixSnapshot() };
  }
}
