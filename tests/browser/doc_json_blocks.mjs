// The ```json code blocks of a Markdown file, each with the heading it stands under.
import fs from 'node:fs';

// [{file, line (1-based, of the opening fence), heading, text}]. Indented fences (in lists) count.
export function jsonBlocks(file) {
  const lines = fs.readFileSync(file, 'utf8').split('\n');
  const blocks = [];
  let heading = '', open = null;
  lines.forEach((line, i) => {
    if (open) {
      if (/^\s*```\s*$/.test(line)) {
        blocks.push({ file, line: open.line, heading: open.heading, text: open.body.join('\n') });
        open = null;
      } else {
        open.body.push(line);
      }
      return;
    }
    const h = /^#{1,6}\s+(.*)$/.exec(line);
    if (h) heading = h[1].trim();
    else if (/^\s*```json\s*$/.test(line)) open = { line: i + 1, heading, body: [] };
  });
  return blocks;
}

// A block's JSON: an object, or a run of members (`"listen": ..., "http": {...}`, a fragment of a
// file) read as the object they would make. Throws if it is neither.
export function parseObjectOrMembers(text) {
  const trimmed = text.trim();
  return JSON.parse(trimmed.startsWith('{') ? trimmed : `{${trimmed}}`);
}
