// Unit tests of the viewer's pure functions: `node --test test/` (run by `make test`).
import assert from "node:assert/strict";
import { test } from "node:test";
import { deflateSync } from "node:zlib";

import {
  bellAt,
  bellState,
  decodeBlock,
  frameAt,
  progressColour,
  timelineRows,
  viewVector,
} from "../src/codec.js";

function block(channels, step, offset) {
  // delta-code int16 channels as kinelab.viz.webgl does, in JS
  const n = channels[0].length;
  const deltas = new Int16Array(channels.length * n);
  channels.forEach((q, c) => {
    let prev = 0;
    for (let i = 0; i < n; i++) {
      deltas[c * n + i] = (q[i] - prev) << 16 >> 16;
      prev = q[i];
    }
  });
  const data = deflateSync(Buffer.from(deltas.buffer)).toString("base64");
  return { coding: "delta-zlib-base64", shape: [channels.length, n], offset, step, missing: -32768, data };
}

test("decodeBlock undoes delta coding with int16 wrap-around and missing samples", async () => {
  const q = [[0, 32767, -32767, 5, -32768, 7], [1, 2, 3, 4, 5, 6]];
  const out = await decodeBlock(block(q, 0.5, [10, -1]));
  assert.equal(out.length, 12);
  assert.deepEqual(Array.from(out.slice(0, 4)), [10, 10 + 32767 * 0.5, 10 - 32767 * 0.5, 12.5]);
  assert.ok(Number.isNaN(out[4]));
  assert.equal(out[5], 13.5);
  assert.deepEqual(Array.from(out.slice(6)), [-0.5, 0, 0.5, 1, 1.5, 2]);
});

test("decodeBlock refuses a block of the wrong size or coding", async () => {
  const b = block([[1, 2, 3]], 1, [0]);
  await assert.rejects(decodeBlock({ ...b, shape: [1, 4] }), /bytes, expected/);
  await assert.rejects(decodeBlock({ ...b, coding: "raw" }), /unknown channel coding/);
});

test("frameAt rounds to the nearest frame and clamps", () => {
  assert.equal(frameAt(0.014, 0, 100, 50), 1);
  assert.equal(frameAt(0.016, 0, 100, 50), 2);
  assert.equal(frameAt(-3, 0, 100, 50), 0);
  assert.equal(frameAt(99, 0, 100, 50), 49);
  assert.equal(frameAt(NaN, 0, 100, 50), 0);
});

const bells = {
  joint: [0, 0, 1, 1],
  start: [1.0, 2.0, 1.5, 0.0],
  middle: [1.5, 2.5, 2.0, 0.5],
  end: [2.0, 3.0, 2.5, 1.0],
  peak: [1, 1, 1, 1],
  kept: [true, true, true, false],
  dependent_on: [-1, -1, -1, 0],
};

test("bellState: weight rises to 1 at the middle, progress runs 0 to 1, removed bells ignored", () => {
  let s = bellState(bells, 1.25, 3);
  assert.equal(s.weight[0], 0.5);
  assert.equal(s.progress[0], 0.25);
  assert.equal(s.weight[1], -1); // joint 1's kept bell starts at 1.5
  assert.ok(Number.isNaN(s.progress[1]));
  s = bellState(bells, 0.5, 3); // only the removed bell of joint 1 spans 0.5 s
  assert.equal(s.weight[1], -1);
  s = bellState(bells, 2.0, 3); // joint 0: end of one bell (w 0) and start of the next (w 0)
  assert.equal(s.weight[0], 0);
  assert.equal(s.weight[1], 1);
  assert.equal(s.progress[1], 0.5);
  assert.equal(s.weight[2], -1);
});

test("bellState of the removed bells: only those, with the bell chosen", () => {
  let s = bellState(bells, 0.5, 3, true); // the removed bell of joint 1 at its middle
  assert.equal(s.weight[1], 1);
  assert.equal(s.progress[1], 0.5);
  assert.equal(s.bell[1], 3);
  assert.equal(s.weight[0], -1);
  assert.equal(s.bell[0], -1);
  s = bellState(bells, 1.25, 3, true); // kept bells span 1.25 s, no removed one does
  assert.deepEqual(Array.from(s.weight), [-1, -1, -1]);
  assert.equal(bellState(bells, 1.25, 3).bell[0], 0);
});

test("timelineRows and bellAt see removed bells only when asked", () => {
  assert.deepEqual(timelineRows(bells, 3, false), [0, 1]);
  const one = { ...bells, kept: [true, true, false, false] };
  assert.deepEqual(timelineRows(one, 3, false), [0]);
  assert.deepEqual(timelineRows(one, 3, true), [0, 1]);
  assert.equal(bellAt(bells, 1, 0.5, false), -1);
  assert.equal(bellAt(bells, 1, 0.5, true), 3);
  assert.equal(bellAt(bells, 0, 2.2, false), 1);
  assert.equal(bellAt(bells, 0, 3.05, false, 0.1), 1);
});

test("progressColour and viewVector", () => {
  const lut = ["#000000", "#808080", "#ffffff"];
  assert.equal(progressColour(lut, 0), "#000000");
  assert.equal(progressColour(lut, 0.5), "#808080");
  assert.equal(progressColour(lut, 7), "#ffffff");
  const [x, y, z] = viewVector(90, 0);
  assert.ok(Math.abs(x) < 1e-12 && Math.abs(y - 1) < 1e-12 && Math.abs(z) < 1e-12);
  const top = viewVector(0, 90); // clamped just below the pole (OrbitControls needs it)
  assert.ok(top[2] > 0.99 && top[2] < 1);
});
