// Unit tests of the live predictions' pure functions: `node --test test/`.
import assert from "node:assert/strict";
import { test } from "node:test";

import { activePredictions, timeLeft } from "../src/codec.js";

// three predictions as kinelab.viz.webgl.predictions_payload sends them (sorted by emitted_at):
// 0 ends at its movement's end (1.30 s), 1 never ended (shown to its predicted end), 2 on another joint
const predictions = {
  joint: [0, 1, 0],
  time: [0.9, 1.2, 2.4],
  emitted_at: [0.95, 1.25, 2.45],
  predicted_end: [1.32, 1.6, 2.9],
  position: [[0.3, 0, 1], [0, 0.2, 1], [0.1, 0.1, 1]],
  end: [1.3, null, 2.95],
  shown_until: [1.3, 1.6, 2.95],
};

function active(t, size = 8) {
  const out = new Int32Array(size);
  const n = activePredictions(predictions, t, out);
  return Array.from(out.subarray(0, n));
}

test("a prediction is shown from its emission until its movement ends", () => {
  assert.deepEqual(active(0.0), []);
  assert.deepEqual(active(0.9499), []); // not yet emitted (the peak is at 0.9 s)
  assert.deepEqual(active(0.95), [0]);
  assert.deepEqual(active(1.25), [0, 1]);
  assert.deepEqual(active(1.2999), [0, 1]);
  assert.deepEqual(active(1.3), [1]); // the movement ended at 1.30 s, before its predicted 1.32 s
  assert.deepEqual(active(1.5999), [1]); // no end: until the predicted end
  assert.deepEqual(active(1.6), []);
  assert.deepEqual(active(2.9), [2]); // ended after its predicted end: shown until the end
  assert.deepEqual(active(2.95), []);
});

test("the output array bounds the count and nothing else is written", () => {
  const out = new Int32Array(1).fill(-7);
  assert.equal(activePredictions(predictions, 1.26, out), 1);
  assert.deepEqual(Array.from(out), [0]);
  const none = new Int32Array(3).fill(-7);
  assert.equal(activePredictions(null, 1.0, none), 0);
  assert.equal(activePredictions({}, 1.0, none), 0);
  assert.equal(activePredictions({ emitted_at: [], shown_until: [] }, 1.0, none), 0);
  assert.deepEqual(Array.from(none), [-7, -7, -7]);
});

test("the time left counts down to the predicted end and stops at zero", () => {
  assert.equal(timeLeft(1.32, 0.95), "0.37 s");
  assert.equal(timeLeft(1.32, 1.32), "0.00 s");
  assert.equal(timeLeft(1.32, 1.5), "0.00 s");
});

test("a live prediction (shown_until null) is shown from its emission until it is removed", () => {
  // as kinelab.viz.widgets.LiveAttention sends them: the movements past their peak, not yet ended
  const live = {
    joint: [0, 1],
    time: [0.9, 1.2],
    emitted_at: [0.95, 1.25],
    predicted_end: [1.32, 1.6],
    position: [[0.3, 0, 1], [0, 0.2, 1]],
    shown_until: [null, 1.4],
  };
  const out = new Int32Array(4);
  const at = (t) => Array.from(out.subarray(0, activePredictions(live, t, out)));
  assert.deepEqual(at(0.9), []); // not yet emitted
  assert.deepEqual(at(0.95), [0]);
  assert.deepEqual(at(1.3), [0, 1]);
  assert.deepEqual(at(1.4), [0]); // a number still ends it
  assert.deepEqual(at(5.0), [0]); // past its predicted end: still moving, still shown
});
