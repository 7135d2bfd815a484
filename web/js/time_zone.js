// One time zone on the whole page: the browser's own, shown with its name (e.g. "Asia/Kolkata")
// wherever a wall-clock time is written, so History's From/To, the playback readout and the
// administration's times read alike.

export function zoneName(tz) {
  try {
    return new Intl.DateTimeFormat(undefined, tz ? { timeZone: tz } : {}).resolvedOptions().timeZone || 'local';
  } catch {
    return 'local';
  }
}

// "2026-12-24 08:57:03 Asia/Kolkata" (with `ms`, "08:57:03.120"); the browser's local time.
export function localStamp(ts, { ms = false } = {}) {
  if (!Number.isFinite(ts)) return '\u2013';
  const d = new Date(ts);
  const p = (n, w = 2) => String(n).padStart(w, '0');
  return `${d.getFullYear()}-${p(d.getMonth() + 1)}-${p(d.getDate())} ${p(d.getHours())}:${p(d.getMinutes())}:` +
    `${p(d.getSeconds())}${ms ? `.${p(d.getMilliseconds(), 3)}` : ''} ${zoneName()}`;
}
