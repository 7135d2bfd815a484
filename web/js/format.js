// Number formatting for the dashboard. Every user-facing number goes through here so that it
// always carries its unit and an unknown value reads as a dash instead of "NaN" or "undefined".

const DASH = '\u2013';

export function isNum(v) {
  return typeof v === 'number' && Number.isFinite(v);
}

// Metres with millimetre resolution: "0.903 m".
export function metres(v, digits = 3) {
  return isNum(v) ? `${v.toFixed(digits)} m` : DASH;
}

// A height and its 1-sigma from the fix's variance szz (m^2): "1.250 ± 0.012 m"; without a
// usable variance just the height.
export function heightWithSigma(z, szz, digits = 3) {
  if (!isNum(z)) return DASH;
  if (!isNum(szz) || szz < 0) return `${z.toFixed(digits)} m`;
  return `${z.toFixed(digits)} ± ${Math.sqrt(szz).toFixed(digits)} m`;
}

// A bare number (for table cells whose column header carries the unit).
export function fixed(v, digits) {
  return isNum(v) ? v.toFixed(digits) : DASH;
}

// Metres shown as centimetres, bare (the column header says "cm").
export function cmFromMetres(v, digits = 2) {
  return isNum(v) ? (v * 100).toFixed(digits) : DASH;
}

export function cmWithUnit(v, digits = 2) {
  return isNum(v) ? `${(v * 100).toFixed(digits)} cm` : DASH;
}

// Seconds, with coarser resolution as the value grows so the text does not flicker.
export function seconds(v) {
  if (!isNum(v)) return DASH;
  if (v < 10) return `${v.toFixed(1)} s`;
  if (v < 3600) return `${Math.round(v)} s`;
  return `${(v / 3600).toFixed(1)} h`;
}

export function rate(v) {
  if (!isNum(v)) return DASH;
  return `${v < 10 ? v.toFixed(1) : Math.round(v)} msg/s`;
}

export function count(v) {
  return isNum(v) ? Math.round(v).toLocaleString('en-US') : DASH;
}

// A share 0..1 as a percentage, "12.5 %".
export function percent(v, digits = 1) {
  return isNum(v) ? `${(v * 100).toFixed(digits)} %` : DASH;
}

// Signed relative change, "-30.3 %", for "fused vs UWB" comparisons.
export function percentChange(from, to) {
  if (!isNum(from) || !isNum(to) || from === 0) return DASH;
  const p = ((to - from) / from) * 100;
  return `${p > 0 ? '+' : ''}${p.toFixed(1)} %`;
}

export { DASH };
