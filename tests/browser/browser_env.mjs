// What every browser test and the dashboard benchmark share: Debian's Chromium headless with the
// project's flags (no sandbox in CI's containers, no GPU, nothing that reaches the network by
// itself), and a plain wait.
export const CHROMIUM_ARGS = ['--headless', '--no-sandbox', '--disable-gpu', '--disable-background-networking',
  '--disable-component-update', '--disable-sync', '--no-first-run', '--disable-quic'];

export const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
