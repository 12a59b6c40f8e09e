// Unit tests of a live stream's frames (LiveAttention.for_stream): `node --test test/`.
import assert from "node:assert/strict";
import { test } from "node:test";

import { bytesView, liveFrames } from "../src/codec.js";

/** m frames of `points` points as the kernel sends them: little-endian float32 (frame, point, axis). */
function packed(m, points, value) {
  const view = new DataView(new ArrayBuffer(m * points * 12));
  for (let f = 0; f < m; f++) {
    for (let p = 0; p < points; p++) {
      for (let k = 0; k < 3; k++) view.setFloat32(4 * ((f * points + p) * 3 + k), value(f, p, k), true);
    }
  }
  return view;
}

const value = (f, p, k) => 100 * f + 10 * p + k + 0.5;

test("the frames land at the end of the positions, channel by channel, NaN before", () => {
  const n = 4;
  const out = new Float32Array(3 * 2 * n).fill(7);
  assert.equal(liveFrames(packed(2, 2, value), 2, 2, n, out), 2);
  for (let p = 0; p < 2; p++) {
    for (let k = 0; k < 3; k++) {
      const c = 3 * p + k;
      assert.ok(Number.isNaN(out[c * n]) && Number.isNaN(out[c * n + 1]));
      assert.equal(out[c * n + 2], value(0, p, k));
      assert.equal(out[c * n + 3], value(1, p, k)); // the last frame at n - 1
    }
  }
});

test("more frames than the positions hold: the oldest are dropped", () => {
  const n = 2;
  const out = new Float32Array(3 * n);
  assert.equal(liveFrames(packed(5, 1, value), 5, 1, n, out), 2);
  assert.deepEqual(Array.from(out), [300.5, 400.5, 301.5, 401.5, 302.5, 402.5]);
});

test("NaN (a missing point) stays NaN; the bytes may come as any binary view", () => {
  const view = packed(1, 1, (f, p, k) => (k === 1 ? NaN : k));
  const out = new Float32Array(3);
  const bytes = new Uint8Array(view.buffer);
  for (const raw of [view, bytes, view.buffer]) {
    liveFrames(raw, 1, 1, 1, out);
    assert.equal(out[0], 0);
    assert.ok(Number.isNaN(out[1]));
    assert.equal(out[2], 2);
  }
  assert.equal(bytesView(null).byteLength, 0);
});

test("a size that does not match is an error, not a wrong picture", () => {
  const out = new Float32Array(3 * 2 * 3);
  assert.throws(() => liveFrames(packed(2, 2, value), 3, 2, 3, out), /bytes, expected/);
  assert.throws(() => liveFrames(packed(2, 2, value), 2, 2, 4, out), /do not match/);
  assert.throws(() => bytesView("text"), /binary/);
});
