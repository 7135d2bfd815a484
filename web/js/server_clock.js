// One age clock for the whole page: a fix's age is the server's "now" minus the fix's own stamp
// `ts` (the server's wall clock when the fix was made), never the time the page happened to
// receive it. The page's clock may differ from the server's: /api/v1/health's `now_ts` gives the
// offset (taken at the middle of the request, so the error is at most half its round trip). The
// answer with the shortest round trip of the last minute is kept: on a loaded machine one answer
// put the clocks 0.6 s apart, which made fresh fixes look 0.6 s older.
// Before the first answer the two clocks are taken as equal.

// A shorter round trip replaces the kept answer at once; a longer one only once it is this old.
const KEEP_BEST_MS = 60000;

export class ServerClock {
  constructor(now = () => Date.now()) {
    this.now = now;
    this.offsetMs = 0;   // server clock minus page clock
    this.known = false;  // the offset came from the server (else 0 assumed)
  }

  // A health answer carrying `nowTs` (epoch ms), asked at sentAt and answered at receivedAt
  // (the page's clock, ms).
  observe(nowTs, sentAt, receivedAt) {
    if (![nowTs, sentAt, receivedAt].every(Number.isFinite) || receivedAt < sentAt) return;
    const rtt = receivedAt - sentAt;
    if (this.known && rtt > this.bestRtt && receivedAt - this.bestAt < KEEP_BEST_MS) return;
    this.offsetMs = nowTs - (sentAt + receivedAt) / 2;
    this.bestRtt = rtt;
    this.bestAt = receivedAt;
    this.known = true;
  }

  serverNow() { return this.now() + this.offsetMs; }

  // Seconds since the fix was made; a fix without `ts` (a server before the field) counts from
  // when the page received it.
  ageS(fix, receivedAt) {
    const made = Number.isFinite(fix.ts) ? fix.ts - this.offsetMs : receivedAt;
    return Math.max(0, (this.now() - made) / 1000);
  }
}
