// Saving a CSV export under the page's name for it (download_name.js). The server names its
// exports itself (Content-Disposition: fixes.csv, zone-events.csv), and a browser prefers that
// name to a link's `download` attribute: so the page fetches the file (which also sends the tab's
// token, that a plain link cannot) and saves it from a blob under its own name. The chunks go into
// the Blob as they come; Chromium spills large blobs to disk.

import { fetchOk } from './api.js';

// Fetches `href` and saves it as `name`; onProgress(bytes) after each chunk. Resolves to the
// byte count; rejects with the ApiError of a refused or failed request.
export async function saveCsv(href, name, onProgress = () => {}) {
  const res = await fetchOk(href);
  const chunks = [];
  let bytes = 0;
  const reader = res.body.getReader();
  for (;;) {
    const { done, value } = await reader.read();
    if (done) break;
    chunks.push(value);
    bytes += value.length;
    onProgress(bytes);
  }
  const url = URL.createObjectURL(new Blob(chunks, { type: 'text/csv' }));
  const a = document.createElement('a');
  a.href = url;
  a.download = name;
  document.body.append(a);
  a.click();
  a.remove();
  // Revoked later, not at once: the browser reads the blob after click() returns.
  setTimeout(() => URL.revokeObjectURL(url), 60000);
  return bytes;
}
