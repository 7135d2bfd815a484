// The dashboard's static module graph: every web/js module reachable from main.js through static
// `import ... from './x.js'` lines (dynamic import() and the worker's own graph are not followed).
// index.html preloads exactly these (modulepreload_links.test.mjs), so the browser fetches them
// in parallel instead of discovering them one import level at a time.
import fs from 'node:fs';
import path from 'node:path';
import { repoRoot } from './server_process.mjs';

export const WEB = path.join(repoRoot, 'web');

export function staticImports(file) {
  const text = fs.readFileSync(file, 'utf8');
  const out = [];
  for (const m of text.matchAll(/^\s*import\s+(?:[^'"]*?\s+from\s+)?['"](\.[^'"]+)['"]/gm)) {
    out.push(path.resolve(path.dirname(file), m[1]));
  }
  return out;
}

// Paths relative to web/ ("js/api.js"), sorted.
export function moduleGraph(entry = path.join(WEB, 'js', 'main.js')) {
  const seen = new Set();
  const walk = (f) => {
    if (seen.has(f)) return;
    seen.add(f);
    for (const g of staticImports(f)) walk(g);
  };
  walk(entry);
  return [...seen].map((f) => path.relative(WEB, f)).sort();
}

// The <link rel="modulepreload"> hrefs of index.html, in order.
export function preloadedModules(html = fs.readFileSync(path.join(WEB, 'index.html'), 'utf8')) {
  return [...html.matchAll(/<link\s+rel="modulepreload"\s+href="([^"]+)"/g)].map((m) => m[1]);
}
