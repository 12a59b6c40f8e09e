// Pure functions of the kinelab viewer: decoding the payload, bell state, time <-> frame.
// No DOM and no three.js here, so `node --test` runs them (js/test/codec.test.js).

/** Bytes of a base64 string. */
export function base64ToBytes(text) {
  if (typeof atob === "function") {
    const bin = atob(text);
    const out = new Uint8Array(bin.length);
    for (let i = 0; i < bin.length; i++) out[i] = bin.charCodeAt(i);
    return out;
  }
  return new Uint8Array(Buffer.from(text, "base64"));
}

/** Inflate zlib ("deflate" in the Compression Streams API) bytes with the native stream. */
export async function inflate(bytes) {
  const stream = new Blob([bytes]).stream().pipeThrough(new DecompressionStream("deflate"));
  return new Uint8Array(await new Response(stream).arrayBuffer());
}

/**
 * Undo the delta coding of int16 channels and scale them: returns a Float32Array laid out
 * (channel, time), NaN where the sample is missing. `raw` holds little-endian int16 deltas.
 */
export function decodeDeltas(raw, block) {
  const [channels, n] = block.shape;
  if (raw.byteLength !== channels * n * 2) {
    throw new Error(`channel block: ${raw.byteLength} bytes, expected ${channels * n * 2}`);
  }
  const view = new DataView(raw.buffer, raw.byteOffset, raw.byteLength);
  const out = new Float32Array(channels * n);
  const step = block.step;
  const missing = block.missing;
  for (let c = 0; c < channels; c++) {
    const offset = block.offset[c];
    let acc = 0;
    const base = c * n;
    for (let i = 0; i < n; i++) {
      acc = ((acc + view.getInt16(2 * (base + i), true)) << 16) >> 16; // int16 wrap-around
      out[base + i] = acc === missing ? NaN : offset + acc * step;
    }
  }
  return out;
}

/** Decode one channel block of the payload (base64 -> inflate -> deltas -> floats). */
export async function decodeBlock(block) {
  if (!block || block.coding !== "delta-zlib-base64") throw new Error("unknown channel coding");
  return decodeDeltas(await inflate(base64ToBytes(block.data)), block);
}

/** Index of the frame nearest time t (s), clamped to [0, n - 1]. */
export function frameAt(t, t0, rate, n) {
  const i = Math.round((t - t0) * rate);
  return Math.max(0, Math.min(n - 1, Number.isFinite(i) ? i : 0));
}

/**
 * Where each joint is in its kept bells at time t: {weight, progress, bell} arrays (length
 * `joints`); weight 0 at a bell's start and end, 1 at its middle, -1 when no kept bell spans t;
 * progress (t - start) / (end - start); bell the index of the bell chosen (-1 for none).
 * Where kept bells of a joint overlap, the larger weight wins (as kinelab.plot.bell_state).
 * With `removed` true, the same for the removed (dependent) bells instead of the kept ones.
 */
export function bellState(bells, t, joints, removed = false) {
  const weight = new Float32Array(joints).fill(-1);
  const progress = new Float32Array(joints).fill(NaN);
  const bell = new Int32Array(joints).fill(-1);
  const n = bells.start.length;
  for (let b = 0; b < n; b++) {
    if (!bells.kept[b] !== removed) continue;
    const start = bells.start[b], middle = bells.middle[b], end = bells.end[b];
    if (t < start || t > end) continue;
    const rise = middle > start ? (t - start) / (middle - start) : 1;
    const fall = end > middle ? (end - t) / (end - middle) : 1;
    const w = Math.min(1, Math.max(0, t <= middle ? rise : fall));
    const j = bells.joint[b];
    if (w > weight[j]) {
      weight[j] = w;
      progress[j] = end > start ? Math.min(1, Math.max(0, (t - start) / (end - start))) : 0.5;
      bell[j] = b;
    }
  }
  return { weight, progress, bell };
}

/** The colour of a bell progress p in [0, 1] from a lookup table of hex colours. */
export function progressColour(lut, p) {
  const k = Math.round(Math.min(1, Math.max(0, p)) * (lut.length - 1));
  return lut[k];
}

/** Rows of the timeline: joints with a kept bell (and with a removed one when asked). */
export function timelineRows(bells, joints, withRemoved) {
  const has = new Uint8Array(joints);
  for (let b = 0; b < bells.start.length; b++) {
    if (bells.kept[b] || withRemoved) has[bells.joint[b]] = 1;
  }
  const rows = [];
  for (let j = 0; j < joints; j++) if (has[j]) rows.push(j);
  return rows;
}

/** The bell of `joint` under time t (kept first, then removed when shown), or -1. */
export function bellAt(bells, joint, t, withRemoved, slack = 0) {
  let best = -1;
  for (let b = 0; b < bells.start.length; b++) {
    if (bells.joint[b] !== joint) continue;
    if (!bells.kept[b] && !withRemoved) continue;
    if (t < bells.start[b] - slack || t > bells.end[b] + slack) continue;
    if (best < 0 || (bells.kept[b] && !bells.kept[best])) best = b;
  }
  return best;
}

/** Camera offset of an (azimuth, elevation) view in degrees, z up (matplotlib's convention). */
export function viewVector(azimDeg, elevDeg) {
  const a = (azimDeg * Math.PI) / 180;
  const e = (Math.min(89.5, Math.max(-89.5, elevDeg)) * Math.PI) / 180;
  return [Math.cos(e) * Math.cos(a), Math.cos(e) * Math.sin(a), Math.sin(e)];
}

/** "12.34 s" */
export function formatTime(t) {
  return `${t.toFixed(2)} s`;
}

/**
 * The predictions shown at time t (s): indices of those with emitted_at <= t < shown_until
 * (the movement's end, else its predicted end; null: until the kernel removes it, as
 * kinelab.viz.widgets.LiveAttention sends the movements not yet ended), written into `out`
 * (an Int32Array, filled in order up to its length); returns how many. `predictions` holds
 * one list per key as kinelab.viz.webgl.predictions_payload sends them; null or empty: none.
 * Allocates nothing.
 */
export function activePredictions(predictions, t, out) {
  if (!predictions || !predictions.emitted_at) return 0;
  const emitted = predictions.emitted_at;
  const until = predictions.shown_until;
  let count = 0;
  // sorted by emitted_at: stop at the first one not yet emitted
  for (let k = 0; k < emitted.length && emitted[k] <= t; k++) {
    if ((until[k] === null || t < until[k]) && count < out.length) out[count++] = k;
  }
  return count;
}

/** Time left until a predicted end (s), never below 0: "0.32 s". */
export function timeLeft(predictedEnd, t) {
  return `${Math.max(0, predictedEnd - t).toFixed(2)} s`;
}

/** A DataView over binary trait data (ipywidgets gives a DataView; also ArrayBuffer, typed arrays). */
export function bytesView(raw) {
  if (!raw) return new DataView(new ArrayBuffer(0));
  if (raw instanceof DataView) return raw;
  if (ArrayBuffer.isView(raw)) return new DataView(raw.buffer, raw.byteOffset, raw.byteLength);
  if (raw instanceof ArrayBuffer) return new DataView(raw);
  throw new Error("live frames: expected binary data");
}

/**
 * Copy the recent frames of a live stream into the viewer's positions: `raw` holds `m` frames
 * of `points` points as little-endian float32 (frame, point, axis), oldest first, as
 * kinelab.viz.widgets.LiveAttention.for_stream sends them; `out` is laid out (channel, time)
 * with `n` frames (channel 3 * point + axis). The frames land at the end of `out` (the last
 * one at n - 1), NaN before them; beyond n, the oldest are dropped. Returns the frames copied.
 */
export function liveFrames(raw, m, points, n, out) {
  const view = bytesView(raw);
  if (view.byteLength !== m * points * 12) {
    throw new Error(`live frames: ${view.byteLength} bytes, expected ${m * points * 12}`);
  }
  if (out.length !== 3 * points * n) throw new Error("live frames: the positions do not match");
  const kept = Math.min(m, n);
  const first = n - kept;
  for (let c = 0; c < 3 * points; c++) {
    const base = c * n;
    for (let i = 0; i < first; i++) out[base + i] = NaN;
    for (let i = 0; i < kept; i++) out[base + first + i] = view.getFloat32(4 * ((m - kept + i) * 3 * points + c), true);
  }
  return kept;
}
