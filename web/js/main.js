// Wires the dashboard together: stream -> state -> views, REST resync on every (re)connect,
// stats polling while live, and the read-only diagnostic handle window.uwbfuse for tests.

import { api, streamUrl, fetchAllFixes, adoptTokenFromUrl, storedToken, tokenAdvice } from './api.js';
import { startFixStream } from './stream_client.js';
import { takeEarlyPlanData } from './stream_boot.js';
import { FixState, parseFix } from './fix_state.js';
import { PlanView, STALE_AFTER_S } from './plan_view.js';
import { StatsTables } from './stats_table.js';
import { FixTable } from './fix_table.js';
import { RateMeter } from './rate_meter.js';
import { renderHealth, anchorAlarmText, healthAgeText } from './health_view.js';
import { ServerClock } from './server_clock.js';
import { liveState } from './live_state.js';
import { rate, count, metres, seconds, cmWithUnit, fixed, heightWithSigma } from './format.js';
import { ErrorSamples, AccuracyView } from './accuracy_view.js';
import { HistoryView } from './history_view.js';
import { ImuView } from './imu_view.js';
import { ImuJobsView } from './imu_jobs_view.js';
import { AdminView } from './admin_view.js';
import { SurveyView } from './survey_view.js';
import { DelayWizard } from './delay_wizard.js';
import { ZonesView } from './zones_view.js';
import { trackSections } from './section_nav.js';
import { TagList } from './tag_list.js';
import { AnchorList } from './anchor_list.js';
import { FloorplanLayer } from './floorplan_layer.js';
import { FloorplanAdmin } from './floorplan_admin.js';
import { SideView } from './side_view.js';

const STATS_PERIOD_MS = 1000;
const TRACKING_PERIOD_MS = 2000; // the anchors' range rate is the change between two answers
const HEALTH_PERIOD_MS = 5000;
const UI_PERIOD_MS = 250;
// The numbers that change with every message (rates, counts, the last-fix table) are written once
// a second (the rate meter has one-second buckets anyway): each write re-lays out the page, which
// with 100 tags on a slow machine costs most of a frame.
const NUMBERS_PERIOD_MS = 1000;

const $ = (id) => document.getElementById(id);

adoptTokenFromUrl(); // before the first request: `?token=` of the page address becomes the tab's token

const state = new FixState();
const meter = new RateMeter();
// One age clock: every age on the page (plan markers and hover, the last-fix table, the header's
// state) is the server's now minus the fix's ts (server_clock.js).
const clock = new ServerClock();
const ageOf = (track) => clock.ageS(track.last, track.receivedAt);

// The hover readout: tag, source, position, sigma and age of the marker under the pointer.
function hoverReadout(box) {
  return (hit, at) => {
    if (!hit || !at) { box.hidden = true; return; }
    const f = hit.fix;
    const sigma = Number.isFinite(f.sxx) && Number.isFinite(f.syy) ? Math.sqrt(Math.max(0, f.sxx + f.syy)) : null;
    box.replaceChildren();
    const line = (k, v) => { const d = document.createElement('div'); const b = document.createElement('b'); b.textContent = k; d.append(b, ` ${v}`); box.append(d); };
    line(hit.tag, hit.source === 'fused' ? 'EKF fused' : 'UWB-only');
    line('x', metres(f.x)); line('y', metres(f.y)); line('z', heightWithSigma(f.z, f.szz));
    line('σ', sigma === null ? '–' : `${cmWithUnit(sigma, 1)} (√(σx²+σy²))`);
    line('age', `${seconds(hit.ageS)}${hit.stale ? ' (stale)' : ''}`);
    line('quality', f.quality);
    if (f.err !== null) line('error', cmWithUnit(f.err, 1));
    box.dataset.tag = hit.tag;
    box.dataset.source = hit.source;
    box.hidden = false;
    const parent = box.parentElement.getBoundingClientRect();
    box.style.left = `${Math.min(at.x + 14, parent.width - box.offsetWidth - 4)}px`;
    box.style.top = `${Math.max(4, Math.min(at.y + 14, parent.height - box.offsetHeight - 4))}px`;
  };
}

// For the first-paint benchmark (ms since navigation): the first plan drawn with a fix and where
// that fix came from ('rest': a tag's last fix asked for at load; 'stream'), and the first plan
// drawn with a fix from the stream.
const firstPaint = { fixMs: null, origin: null, streamFixMs: null };
let streamFixTaken = false;
function onPlanDrawn(t) {
  if (firstPaint.fixMs === null && state.tags.size > 0) { firstPaint.fixMs = t; firstPaint.origin = streamFixTaken ? 'stream' : 'rest'; }
  if (firstPaint.streamFixMs === null && streamFixTaken) firstPaint.streamFixMs = t;
}
const plan = new PlanView($('plan'), state, { onHover: hoverReadout($('plan-hover')), onDraw: onPlanDrawn, ageOf });
const sideView = new SideView($('side-view'), state, { box: $('side-box') });
const floorplan = new FloorplanLayer();
const samples = new ErrorSamples();
const accuracy = new AccuracyView({ cdf: $('err-cdf'), cdfHover: $('err-cdf-hover'), histUwb: $('err-hist-uwb'), histFused: $('err-hist-fused'),
  scatterGrid: $('scatter-grid'), summary: $('accuracy-summary') }, samples);
const history = new HistoryView({
  form: $('history-form'), run: $('hist-run'), from: $('hist-from'), to: $('hist-to'), tag: $('hist-tag'),
  source: $('hist-source'), load: $('hist-load'), status: $('hist-status'), csv: $('hist-csv'), plan: $('hist-plan'),
  play: $('hist-play'), stepBack: $('hist-step-back'), stepFwd: $('hist-step-fwd'), speed: $('hist-speed'),
  slider: $('hist-slider'), clock: $('hist-clock'), zoneLabels: document.querySelectorAll('#history-form .tz-name'),
});
const imu = new ImuView({ input: $('imu-files'), status: $('imu-status'), allanCanvas: $('allan-chart'),
  allanTable: $('allan-terms-box'), allanInfo: $('allan-info'), calibBox: $('calib-box') });
const imuJobs = new ImuJobsView({
  calibForm: $('imu-run-calib-form'), acc: $('imu-run-acc'), gyro: $('imu-run-gyro'), initStatic: $('imu-run-init-static'),
  allanForm: $('imu-run-allan-form'), rates: $('imu-run-rates'), rate: $('imu-run-rate'), sensor: $('imu-run-sensor'),
  units: $('imu-run-units'), taus: $('imu-run-taus'), progress: $('imu-job-progress'), text: $('imu-job-text'), status: $('imu-job-status'),
}, { onResult: (kind, result) => imu.showServerResult(kind, result) });
// The run the server writes to now (health's `run`): the header, Position error, Accuracy and
// the Administration panel's Stop / Mark arrival all use this one.
let currentRun = null;
const admin = new AdminView({
  tokenForm: $('token-form'), token: $('admin-token'), tokenState: $('token-state'), forget: $('token-forget'),
  status: $('admin-status'), anchorsBody: $('anchors-edit').tBodies[0], addAnchor: $('anchor-add'),
  saveAnchors: $('anchors-save'), pointsBody: $('points-edit').tBodies[0], newPoint: $('point-new'),
  runName: $('run-new-name'), startRun: $('run-start'), stopRun: $('run-stop'), arrivalTag: $('arrival-tag'),
  arrivalPoint: $('arrival-point'), arrivalT: $('arrival-t'), markArrival: $('arrival-mark'),
  confirmDialog: $('confirm-dialog'),
}, { onChanged: () => { resync(); history.refreshRuns(); }, currentRun: () => currentRun, onToken: () => stream.retryNow(streamUrl()) });
const floorplanAdmin = new FloorplanAdmin({
  file: $('floorplan-file'), upload: $('floorplan-upload'), originX: $('floorplan-origin-x'), originY: $('floorplan-origin-y'),
  mpp: $('floorplan-mpp'), rotation: $('floorplan-rotation'), savePlacement: $('floorplan-place-save'),
  calib: $('floorplan-calib'), calibPoints: $('floorplan-calib-points'), distance: $('floorplan-calib-distance'),
  at1x: $('floorplan-calib-x'), at1y: $('floorplan-calib-y'), direction: $('floorplan-calib-direction'),
  compute: $('floorplan-calib-compute'), clearPoints: $('floorplan-calib-clear'), status: $('floorplan-status'),
}, floorplan, { onChanged: () => loadFloorplan() });

// The floor plan on (re)connect and after an upload or a new placement; both plans draw it.
async function loadFloorplan() {
  await floorplan.load();
  notice('floorplan-notice', floorplan.error);
  plan.setFloorplan(floorplan);
  history.plan.setFloorplan(floorplan);
  floorplanAdmin.refresh();
}
const survey = new SurveyView({
  duration: $('survey-duration'), bias: $('survey-bias'), start: $('survey-start'), cancel: $('survey-cancel'),
  progress: $('survey-progress'), progressText: $('survey-progress-text'), status: $('survey-status'),
  result: $('survey-result'), apply: $('survey-apply'), versions: $('survey-versions'),
}, { onApplied: () => resync() });
const delayWizard = new DelayWizard({
  tag: $('delay-tag'), point: $('delay-point'), duration: $('delay-duration'), prompt: $('delay-prompt'), start: $('delay-start'),
  progress: $('delay-progress'), result: $('delay-result'), delay: $('delay-value'), resultBody: $('delay-residuals').tBodies[0],
  verdict: $('delay-verdict'), apply: $('delay-apply'), status: $('delay-status'), inForceBody: $('delays-in-force').tBodies[0],
});
delayWizard.refreshInForce();
const zones = new ZonesView({
  body: $('zones-table').tBodies[0], name: $('zone-name'), draw: $('zone-draw'), finish: $('zone-finish'),
  cancel: $('zone-cancel'), dwell: $('zone-dwell'), save: $('zones-save'), status: $('zones-status'), hint: $('zone-hint'),
  edit: $('zone-edit'), editId: $('zone-edit-id'), editName: $('zone-edit-name'), editZMin: $('zone-edit-zmin'),
  editZMax: $('zone-edit-zmax'), editSave: $('zone-edit-save'), editCancel: $('zone-edit-cancel'),
  eventsZone: $('zone-events-zone'), eventsCsv: $('zone-events-csv'),
}, plan, { serverNow: () => clock.serverNow() });
trackSections($('sticky-bar'), document.querySelector('nav.sections'));
const fixTable = new FixTable($('fix-table'), state, ageOf);
const tagList = new TagList({ body: $('tag-list').tBodies[0], search: $('tag-search'), quality: $('tag-quality'),
  source: $('tag-source'), summary: $('tag-summary') }, state,
  { ageOf, staleAfterS: STALE_AFTER_S, zonesOf: (tag) => zones.occupancy.zonesOf(tag) });
$('tag-filter').addEventListener('submit', (ev) => ev.preventDefault());
const anchorList = new AnchorList({ body: $('anchor-list').tBodies[0] }, { ageOfTs: (ts) => clock.ageS({ ts }, Date.now()) });
// The lists are refreshed only while on screen or within a screen of it: with 100 tags their
// once-a-second texts would otherwise re-lay out a panel nobody sees.
let listsInView = true;
new IntersectionObserver((entries) => {
  listsInView = entries.some((e) => e.isIntersecting);
  if (listsInView) { tagList.refresh(); anchorList.refresh(); }
}, { rootMargin: '100% 0px' }).observe(document.querySelector('.lists-panel'));
const stats = new StatsTables({
  overall: $('stats-table'), points: $('points-table'), comparison: $('stats-compare'), runLabel: $('stats-run'),
});
let conn = { name: 'connecting', retryAt: null };
let streamOpenMs = null; // performance.now() when the stream first opened, for the first-paint benchmark
let wasLive = false;      // the stream was open once: from then on, not live means connection lost
let healthRun = null;                                 // health's run: is it stopped?
let healthOk = { at: null, error: '' };               // the System panel's last answer (page clock)
let shownState = { name: 'connecting', text: 'connecting\u2026' };
let ignoredMessages = 0;

function notice(where, text) {
  const el = $(where);
  el.textContent = text;
  el.hidden = !text;
}

// ---- connection state ----------------------------------------------------------------------
// The age of the newest fix held (s, server clock), or null with none.
function newestFixAgeS() {
  let best = null;
  for (const entry of state.tags.values())
    for (const tr of [entry.uwb, entry.fused]) if (tr) { const a = ageOf(tr); if (best === null || a < best) best = a; }
  return best;
}

function renderConn() {
  const el = $('conn-state');
  shownState = liveState({ conn, run: healthRun, newestAgeS: newestFixAgeS(), staleAfterS: STALE_AFTER_S });
  if (el.dataset.state !== shownState.name) el.dataset.state = shownState.name;
  if (el.textContent !== shownState.text) el.textContent = shownState.text;
  // Screen readers hear state changes only, not the countdown ticking.
  const spoken = `connection ${shownState.name}`;
  const live = $('conn-announce');
  if (live.textContent !== spoken) live.textContent = spoken;
  const ageText = healthAgeText({ lastOkAt: healthOk.at, now: Date.now(), live: conn.name === 'live', error: healthOk.error });
  const box = $('health-age');
  if (box.textContent !== ageText) { box.textContent = ageText; box.hidden = !ageText; $('health').classList.toggle('out-of-date', Boolean(ageText)); }
}

// ---- stream --------------------------------------------------------------------------------
// Messages come decoded and validated, in batches (stream_worker.js, fix_batcher.js).
const streamStats = { messages: 0, decodeMs: 0, fixes: 0, handleMs: 0 }; // for the browser benchmark
function onBatch({ fixes, zoneEvents = [], messages, bad, ignored, decodeMs }) {
  const t0 = performance.now();
  meter.tick(messages);
  state.rejected += bad;
  ignoredMessages += ignored;
  let changed = false;
  for (const fix of fixes) {
    state.fixesReceived += 1;
    if (state.accept(fix)) { changed = true; streamFixTaken = true; }
    tagList.countFix(fix.tag);
    samples.add(fix);
  }
  if (changed) { plan.invalidate(); sideView.invalidate(); }
  if (zoneEvents.length) zones.onEvents(zoneEvents);
  streamStats.messages += messages;
  streamStats.decodeMs += decodeMs;
  streamStats.fixes += fixes.length;
  streamStats.handleMs += performance.now() - t0;
}

// The accuracy charts start from the run's stored fixes, then follow the stream (ids dedupe).
let samplesGen = 0;
async function loadRunSamples(run) {
  if (run === null || run === undefined) return;
  const gen = ++samplesGen;
  if (samples.run !== run) samples.reset(run);
  try {
    const { fixes } = await fetchAllFixes({ run }, { max: 2 * samples.max, cancelled: () => gen !== samplesGen });
    if (gen !== samplesGen) return;
    for (const m of fixes) { const f = parseFix(m); if (f) samples.add(f); }
  } catch (e) {
    notice('stats-notice', `Error distribution incomplete: ${e.message}`);
  }
}

// Each tag's last fix per source (the answer of api.tags()) into the live state.
function acceptLastFixes(tags) {
  for (const t of tags) {
    for (const [source, f] of Object.entries((t && t.last) || {})) {
      const fix = parseFix(f && { tag: t.tag, source, ...f });
      if (fix) state.accept(fix);
    }
  }
}

// The anchors, reference points and tags' last fixes (api.anchors(), api.referencePoints(),
// api.tags(), as Promise.allSettled answers) to every view that shows them.
function applyPlanData([anchors, refPoints, tags]) {
  const failed = [anchors, refPoints, tags].filter((r) => r.status === 'rejected').map((r) => r.reason.message);
  notice('api-notice', failed.length ? `Could not load: ${failed.join('; ')}` : '');
  const geometry = {
    anchors: anchors.status === 'fulfilled' ? anchors.value : undefined,
    refPoints: refPoints.status === 'fulfilled' ? refPoints.value : undefined,
  };
  plan.setGeometry(geometry);
  sideView.setGeometry(geometry);
  history.setGeometry(geometry);
  admin.setGeometry(geometry);
  if (geometry.refPoints) delayWizard.setPoints(geometry.refPoints);
  if (geometry.anchors) anchorList.setAnchors(geometry.anchors);
  if (geometry.refPoints) accuracy.setRefPoints(geometry.refPoints);
  if (tags.status === 'fulfilled') {
    $('known-tags').replaceChildren(...tags.value.filter((t) => t && typeof t.tag === 'string').map((t) => new Option(t.tag)));
    acceptLastFixes(tags.value);
    plan.invalidate();
    sideView.invalidate();
  }
}

async function resync() {
  const gen = state.generation;
  const answers = await Promise.allSettled([api.anchors(), api.referencePoints(), api.tags()]);
  if (gen !== state.generation) return; // a newer connection is resyncing already
  applyPlanData(answers);
  zones.load(); // the zones and who is inside them now; the stream's zone events keep it current
  pollHealth();
  history.refreshRuns();
  loadFloorplan();
}

// The plan before the stream has opened: the data stream_boot.js asked for at load, with each
// tag's last fix as the server holds it. Its age is the server clock's (health's now_ts), so an
// old fix is drawn stale from the first frame, and the header says "connecting" until the stream
// is open. Only the plan is given it: the other views wait for the resync on open, off the path
// to the first frame. Once the stream is open, the resync and the stream's fixes take over.
// The plan's first frame waits for these answers (or the stream's open, whichever is first).
async function paintBeforeStream() {
  const early = takeEarlyPlanData();
  if (!early) return;
  plan.hold(true);
  try {
    const [anchors, refPoints, tags, health] = await early;
    if (state.generation !== 0) return; // the stream opened first: its resync is the newer answer
    if (health.status === 'fulfilled') {
      const { health: h, sentAt, receivedAt } = health.value;
      clock.observe(h.now_ts, sentAt, receivedAt);
      healthRun = h.run || null;
    }
    plan.setGeometry({ anchors: anchors.status === 'fulfilled' ? anchors.value : undefined,
      refPoints: refPoints.status === 'fulfilled' ? refPoints.value : undefined });
    if (tags.status === 'fulfilled') acceptLastFixes(tags.value);
  } finally {
    plan.hold(false);
  }
}

// A stream that will not open may be refused for want of a token (--require-read-token): the
// browser does not tell why a WebSocket failed, so ask REST once per failed attempt.
async function checkAccess() {
  const asked = storedToken();
  try {
    await api.health();
    notice('token-notice', '');
  } catch (e) {
    // An answer about a token the tab no longer holds (one was typed meanwhile, and the stream may
    // be live on it already) says nothing about the current one.
    if (e.status === 401 && storedToken() === asked && conn.name !== 'live')
      notice('token-notice', tokenAdvice(Boolean(asked), `${location.origin}${location.pathname}`));
  }
}

const streamOpts = {
  onBatch,
  onState: (s) => {
    // The plan is veiled as "not live" only once a connection was lost: during the first connect
    // its fixes are the server's last ones, drawn stale by their own age where they are old.
    if (s.name === 'live') wasLive = true;
    conn = s; renderConn(); plan.setStale(wasLive && s.name !== 'live');
    if (s.name === 'live') { notice('token-notice', ''); pollStats(); pollTracking(); }
    if (s.name === 'reconnecting') checkAccess();
  },
  onOpen: () => { if (streamOpenMs === null) streamOpenMs = performance.now(); plan.hold(false); state.newConnection(); resync(); },
};

// ---- polling (only while live: there is no point asking a server that is not there) --------
let statsTimer = null, statsBusy = false;
async function pollStats() {
  clearTimeout(statsTimer);
  if (conn.name !== 'live' || statsBusy) return;
  statsBusy = true;
  try {
    stats.update(await api.stats(currentRun));
    notice('stats-notice', '');
  } catch (e) {
    notice('stats-notice', `Statistics unavailable: ${e.message}`);
  } finally {
    statsBusy = false;
    statsTimer = setTimeout(pollStats, STATS_PERIOD_MS);
  }
}

let trackingTimer = null, trackingPolls = 0;
const SURVEY_EVERY_POLLS = 5; // the anchors' surveyed positions change rarely: every 10 s is enough
async function pollTracking() {
  clearTimeout(trackingTimer);
  if (conn.name !== 'live') return;
  if (trackingPolls++ % SURVEY_EVERY_POLLS === 0) api.survey().then((b) => anchorList.setSurvey(b), () => {});
  try {
    const body = await api.tracking();
    tagList.setTracking(body);
    anchorList.setTracking(body);
    notice('lists-notice', '');
  } catch (e) {
    notice('lists-notice', `Ranges per tag and anchor unavailable: ${e.message}`);
  }
  trackingTimer = setTimeout(pollTracking, TRACKING_PERIOD_MS);
}

let healthTimer = null;
async function pollHealth() {
  clearTimeout(healthTimer);
  if (conn.name !== 'live') return;
  try {
    const sentAt = Date.now();
    const h = await api.health();
    clock.observe(h.now_ts, sentAt, Date.now());
    healthOk = { at: Date.now(), error: '' };
    healthRun = h.run || null;
    renderHealth($('health'), h);
    notice('anchor-alarm', anchorAlarmText(h));
    const run = h.run ? h.run.id : null;
    if (run !== currentRun) { currentRun = run; loadRunSamples(run); pollStats(); }
    $('run-name').textContent = h.run && h.run.name ? `${h.run.name} (run ${h.run.id})` : '';
  } catch (e) {
    // The last answer stays, marked out of date (renderConn) instead of wiped.
    healthOk = { ...healthOk, error: e.message };
    if (healthOk.at === null) renderHealth($('health'), null);
  }
  renderConn();
  healthTimer = setTimeout(pollHealth, HEALTH_PERIOD_MS);
}

// ---- layer toggles ---------------------------------------------------------------------------
for (const box of document.querySelectorAll('input[data-layer]')) {
  plan.setLayer(box.dataset.layer, box.checked);
  box.addEventListener('change', () => plan.setLayer(box.dataset.layer, box.checked));
}

$('trail-window').addEventListener('change', (ev) => { state.setTrailWindow(Number(ev.target.value)); plan.invalidate(true); });
$('plan-reset').addEventListener('click', () => plan.resetView());

// ---- periodic text updates -------------------------------------------------------------------
const setText = (id, text) => { const el = $(id); if (el.textContent !== text) el.textContent = text; };
setInterval(() => {
  setText('msg-rate', rate(meter.perSecond()));
  setText('fix-count', `${count(state.fixesReceived)} fixes`);
  const bad = state.rejected + state.droppedTags;
  setText('bad-count', bad ? `${count(bad)} rejected msgs` : '');
  fixTable.refresh();
  if (listsInView) { tagList.refresh(); anchorList.refresh(); }
}, NUMBERS_PERIOD_MS);
setInterval(() => {
  renderConn();
  const zoomText = plan.zoom === 1 ? '' : `zoom ${fixed(plan.zoom, plan.zoom < 10 ? 2 : 0)}×`;
  if ($('plan-zoom').textContent !== zoomText) $('plan-zoom').textContent = zoomText;
  const stale = plan.staleTags();
  const staleText = stale.length ? `stale (no fix for ${STALE_AFTER_S} s): ${stale.slice(0, 8).join(', ')}${stale.length > 8 ? ` and ${stale.length - 8} more` : ''}` : '';
  if ($('stale-tags').textContent !== staleText) { $('stale-tags').textContent = staleText; plan.invalidate(true); }
}, UI_PERIOD_MS);

// ---- read-only diagnostics for tests and the console -----------------------------------------
Object.defineProperty(window, 'uwbfuse', {
  value: Object.freeze({
    get fixesReceived() { return state.fixesReceived; },
    get lastFix() { return state.lastFixSnapshot(); },
    get connection() { return conn.name; },
    get liveState() { return { ...shownState }; },
    get clockOffsetMs() { return clock.known ? clock.offsetMs : null; },
    get streamInWorker() { return stream.inWorker; },
    get streamStats() { return { ...streamStats }; },
    get tokenNotice() { return $('token-notice').hidden ? '' : $('token-notice').textContent; },
    get rejected() { return state.rejected; },
    get ignored() { return ignoredMessages; },
    get staleTags() { return plan.staleTags(); },
    get planVeiled() { return plan.stale; },
    get planDraws() { return { ...plan.drawStats }; },
    // ms since navigation: the stream's first open, the first plan drawn with a fix (and that
    // fix's origin: 'rest' or 'stream'), the first plan drawn with a fix from the stream.
    get timing() {
      return { streamOpenMs, firstFixDrawnMs: firstPaint.fixMs, firstFixOrigin: firstPaint.origin, firstStreamFixDrawnMs: firstPaint.streamFixMs };
    },
    get planMarkers() { return plan.drawnMarkers(); },
    get sideView() { return sideView.snapshot(); },
    get floorplan() { return floorplan.snapshot(); },
    get floorplanAdmin() { return { ...floorplanAdmin.snapshot(), log: floorplanAdmin.log.slice() }; },
    get zoom() { return plan.zoom; },
    get samples() { return { run: samples.run, uwb: samples.bySource.uwb.length, fused: samples.bySource.fused.length }; },
    get accuracy() { return accuracy.info; },
    get history() { return history.snapshot(); },
    get imu() { return imu.snapshot(); },
    get imuJobs() { return imuJobs.snapshot(); },
    get admin() { return admin.log.slice(); },
    get survey() { return survey.log.slice(); },
    get tagList() { return tagList.snapshot(); },
    get anchorList() { return anchorList.snapshot(); },
    get zones() { return zones.snapshot(); },
    worldToPlanPx(x, y) { return plan.tf ? plan.tf.toPx(x, y) : null; },
    historyWorldToPx(x, y) { return history.plan.tf ? history.plan.tf.toPx(x, y) : null; },
  }),
  writable: false,
  configurable: false,
});

renderConn();
const stream = startFixStream(streamUrl(), streamOpts);
paintBeforeStream();
