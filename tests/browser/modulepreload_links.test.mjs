// index.html preloads the whole static module graph of main.js (module_graph.mjs), and nothing
// else, so the list never goes stale when a module is added, renamed or dropped.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { moduleGraph, preloadedModules } from './module_graph.mjs';

test('index.html has a modulepreload link for every module main.js imports, and no other', () => {
  const graph = moduleGraph();
  const links = preloadedModules();
  assert.ok(graph.length > 10, `the graph was walked (${graph.length} modules)`);
  const fix = graph.map((m) => `  <link rel="modulepreload" href="${m}">`).join('\n');
  assert.deepEqual(links, graph, `index.html's modulepreload links (sorted) must be exactly:\n${fix}`);
});
