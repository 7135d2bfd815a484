// Pre-rendered plan markers. Anti-aliased paths are slow to rasterise in software (a browser
// without GPU raster: 200 filled and stroked markers took a third of a 60 Hz frame); copying a
// small bitmap is not. A sprite is drawn once per look (kind, colour, size, pixel ratio) and then
// copied to every marker position, snapped to the device pixel grid (at most half a device pixel
// off, which the eye cannot tell from the exact position).

const MAX_SPRITES = 512; // distinct looks held (ellipse shapes mostly); all dropped when full

export class SpriteCache {
  constructor() {
    this.map = new Map();
  }

  clear() { this.map.clear(); }

  // The sprite for `key`: a canvas of (2 * halfCss) CSS px square at `dpr`, drawn by
  // draw(ctx) with the origin at its centre, in CSS px.
  get(key, halfCss, dpr, draw) {
    let s = this.map.get(key);
    if (s) return s;
    if (this.map.size >= MAX_SPRITES) this.map.clear();
    const half = Math.ceil(halfCss * dpr);
    const c = document.createElement('canvas');
    c.width = c.height = 2 * half;
    const ctx = c.getContext('2d');
    ctx.setTransform(dpr, 0, 0, dpr, half, half);
    draw(ctx);
    s = { canvas: c, half };
    this.map.set(key, s);
    return s;
  }
}

// Copies sprite s centred on CSS position (px, py); ctx has the identity transform.
export function blit(ctx, s, px, py, dpr) {
  ctx.drawImage(s.canvas, Math.round(px * dpr) - s.half, Math.round(py * dpr) - s.half);
}
