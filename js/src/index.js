// Entry point of the kinelab viewer bundle (kinelab/viz/static/viewer.js).
// - anywidget: `export default { render }` (kinelab.widgets.AttentionPlayer);
// - the exported page: a <script type="application/json" id="kinelab-viewer-data"> next to a
//   <div id="kinelab-viewer"> is found and mounted when the module runs.

import { decodeBlock } from "./codec.js";
import { Viewer } from "./viewer.js";

/** Decode a payload's channels and build a Viewer in `root`. */
export async function createViewer(root, payload, options = {}) {
  if (!payload || payload.format !== "kinelab-viewer") throw new Error("not a kinelab viewer payload");
  if (payload.live) {
    // a live stream (LiveAttention.for_stream): no recording; the frames come with `live` updates
    const J = payload.joints.length;
    const positionsDecoded = new Float32Array(3 * J * payload.n).fill(NaN);
    const speedDecoded = new Float32Array(J * payload.n).fill(NaN);
    return new Viewer(root, { ...payload, positionsDecoded, speedDecoded }, options);
  }
  const [positionsDecoded, speedDecoded] = await Promise.all([
    decodeBlock(payload.positions),
    decodeBlock(payload.speed),
  ]);
  return new Viewer(root, { ...payload, positionsDecoded, speedDecoded }, options);
}

function showError(root, error) {
  const box = document.createElement("pre");
  box.style.color = "#b00";
  box.textContent = `kinelab viewer: ${error && error.message ? error.message : error}`;
  root.replaceChildren(box);
}

async function render({ model, el }) {
  const payload = {
    ...model.get("payload"),
    bells: model.get("bells"),
    speed: model.get("speed"),
    predictions: model.get("predictions"),
    view: model.get("view") || model.get("payload").view,
  };
  let viewer;
  try {
    viewer = await createViewer(el, payload, {
      onPause: (t) => {
        model.set("time", t);
        model.save_changes();
      },
    });
  } catch (error) {
    showError(el, error);
    return undefined;
  }
  const onBells = () => viewer.setBells(model.get("bells"));
  const onSpeed = async () => viewer.setSpeed(await decodeBlock(model.get("speed")));
  const onView = () => viewer.setView(model.get("view"));
  const onPredictions = () => viewer.setPredictions(model.get("predictions"));
  const onSeek = () => {
    const t = model.get("time");
    if (Math.abs(t - viewer.time) > 1e-9) {
      viewer.setPlaying(false);
      viewer.seek(t);
    }
  };
  const onPlaying = () => viewer.setPlaying(model.get("playing"));
  // a live stream: one message sets `frames` (binary) and `live` (the state) together
  const onLive = () => viewer.setLive(model.get("live"), model.get("frames"));
  if (payload.live && model.get("live") && model.get("live").time !== undefined) onLive();
  model.on("change:bells", onBells);
  model.on("change:speed", onSpeed);
  model.on("change:view", onView);
  model.on("change:predictions", onPredictions);
  model.on("change:time", onSeek);
  model.on("change:playing", onPlaying);
  model.on("change:live", onLive);
  el.kinelabViewer = viewer;
  return () => {
    model.off("change:bells", onBells);
    model.off("change:speed", onSpeed);
    model.off("change:view", onView);
    model.off("change:predictions", onPredictions);
    model.off("change:time", onSeek);
    model.off("change:playing", onPlaying);
    model.off("change:live", onLive);
    viewer.dispose();
  };
}

export default { render };

async function boot() {
  const data = document.getElementById("kinelab-viewer-data");
  const root = document.getElementById("kinelab-viewer");
  if (!data || !root || root.kinelabViewer) return;
  try {
    const viewer = await createViewer(root, JSON.parse(data.textContent), { keyboardTarget: document });
    root.kinelabViewer = viewer;
    window.kinelabViewer = viewer; // for tests and the browser console
  } catch (error) {
    showError(root, error);
    throw error;
  }
}

if (typeof document !== "undefined" && document.getElementById("kinelab-viewer-data")) boot();
