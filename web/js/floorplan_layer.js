// The floor plan under the plan view: the image from GET /api/v1/floorplan, placed by GET
// /api/v1/floorplan/placement (floorplan_geometry.js), drawn into the plan's cached background
// (plan_view.js setFloorplan), so it costs nothing per frame; only zoom, pan or a new image
// redraw it.

import { fetchOk, api } from './api.js';
import { DEFAULT_PLACEMENT, imageCanvasTransform, imageCorners } from './floorplan_geometry.js';

// Drawn a little transparent: a floor plan is mostly black lines on white, and at full strength
// it would outshine the grid and, in the dark scheme, the whole page.
const FLOORPLAN_ALPHA = 0.75;

// SVG goes through an <img> from a data: URL (the page's policy allows data: images, and an SVG
// drawn as an image never runs script); PNG and JPEG are decoded straight from the bytes.
async function decodeImage(blob) {
  if (blob.type === 'image/svg+xml') {
    const img = new Image();
    img.src = `data:image/svg+xml;charset=utf-8,${encodeURIComponent(await blob.text())}`;
    await img.decode();
    return { image: img, width: img.naturalWidth, height: img.naturalHeight };
  }
  const bmp = await createImageBitmap(blob);
  return { image: bmp, width: bmp.width, height: bmp.height };
}

export class FloorplanLayer {
  constructor() {
    this.image = null;
    this.width = 0; this.height = 0; // px
    this.mediaType = null;
    this.bytes = 0;
    this.etag = null; // of the image held, so a new placement does not fetch it again
    this.placement = DEFAULT_PLACEMENT;
    this.error = '';
    this.loads = 0;
  }

  // Loads the placement and, when the placement says one is stored, the image (asking for one
  // that is not there would log a 404 in the console). Resolves to true when something changed.
  async load() {
    this.loads += 1;
    let answer;
    try {
      answer = await api.floorplanPlacement();
    } catch (e) {
      this.error = `floor plan placement: ${e.message}`;
      return false;
    }
    const { image, ...placement } = answer;
    this.placement = placement;
    this.error = '';
    if (!image) {
      const had = this.image !== null;
      this.image = null; this.width = this.height = this.bytes = 0; this.mediaType = null; this.etag = null;
      return had;
    }
    if (image.etag === this.etag && this.image) return true; // the placement may have changed
    let blob;
    try {
      blob = await (await fetchOk('/api/v1/floorplan', { cache: 'no-cache' })).blob();
    } catch (e) {
      this.error = `floor plan: ${e.message}`;
      return false;
    }
    try {
      Object.assign(this, await decodeImage(blob));
      this.mediaType = blob.type;
      this.bytes = blob.size;
      this.etag = image.etag;
    } catch {
      this.image = null;
      this.etag = null;
      this.error = `floor plan: the browser cannot decode the stored ${blob.type} image`;
    }
    return true;
  }

  setPlacement(placement) { this.placement = placement; }

  // Into the plan's background canvas, clipped to the plot; `tf` maps metres to CSS px.
  draw(ctx, tf, rect, dpr) {
    if (!this.image) return;
    ctx.save();
    ctx.beginPath();
    ctx.rect(rect.x, rect.y, rect.w, rect.h);
    ctx.clip();
    ctx.setTransform(...imageCanvasTransform(this.placement, tf.toPx, dpr));
    ctx.globalAlpha = FLOORPLAN_ALPHA;
    ctx.imageSmoothingQuality = 'high';
    ctx.drawImage(this.image, 0, 0, this.width, this.height);
    ctx.restore();
  }

  // For tests and the console.
  snapshot() {
    return {
      loaded: this.image !== null, mediaType: this.mediaType, bytes: this.bytes, width: this.width, height: this.height,
      placement: this.placement, corners: this.image ? imageCorners(this.placement, this.width, this.height) : [],
      error: this.error, loads: this.loads,
    };
  }
}
