// IMU recordings for the browser tests of the IMU tools: deterministic Gaussian noise (a test
// must not depend on Math.random) and the imu_tk Xsens calibration recording of ../shared.
import fs from 'node:fs';
import path from 'node:path';
import zlib from 'node:zlib';
import { repoRoot } from './server_process.mjs';

export const XSENS = path.join(repoRoot, '..', 'shared', 'datasets', 'imu-tk-xsens');

// A generator of standard normal samples from `seed` (LCG + Box-Muller).
export function gaussian(seed) {
  let s = seed >>> 0;
  const u = () => { s = (s * 1664525 + 1013904223) >>> 0; return (s + 0.5) / 4294967296; };
  return () => Math.sqrt(-2 * Math.log(u())) * Math.cos(2 * Math.PI * u());
}

// The Xsens accelerometer and gyroscope files, decompressed into `dir`: {acc, gyro} paths.
export function writeXsens(dir) {
  const acc = path.join(dir, 'acc.mat'), gyro = path.join(dir, 'gyro.mat');
  fs.writeFileSync(acc, zlib.gunzipSync(fs.readFileSync(path.join(XSENS, 'xsens_acc.mat.gz'))));
  fs.writeFileSync(gyro, zlib.gunzipSync(fs.readFileSync(path.join(XSENS, 'xsens_gyro.mat.gz'))));
  return { acc, gyro };
}
