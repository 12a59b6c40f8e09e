// The kinelab attention-point viewer: a three.js scene (joints, bones, attention points,
// trails, floor) with its controls, the timeline of kept bells and a speed panel.
// Every text coming from the data (joint and subject names, titles) is set with
// textContent or drawn on a canvas: never parsed as markup.

import {
  Color,
  CylinderGeometry,
  DirectionalLight,
  AmbientLight,
  BufferAttribute,
  BufferGeometry,
  GridHelper,
  InstancedMesh,
  LineBasicMaterial,
  LineSegments,
  Matrix4,
  MeshLambertMaterial,
  PerspectiveCamera,
  Quaternion,
  Points,
  Scene,
  ShaderMaterial,
  Vector3,
  WebGLRenderer,
} from "three";
import { OrbitControls } from "three/examples/jsm/controls/OrbitControls.js";
import {
  activePredictions,
  bellAt,
  bellState,
  decodeBlock,
  formatTime,
  frameAt,
  liveFrames,
  progressColour,
  timeLeft,
  timelineRows,
  viewVector,
} from "./codec.js";

const CSS = `
.klv{font:12px system-ui,sans-serif;color:#222;outline:none;max-width:1340px;user-select:none}
.klv-title{font-weight:600;font-size:13px;margin:0 0 4px;white-space:nowrap;overflow:hidden;text-overflow:ellipsis}
.klv-main{display:flex;gap:6px}
.klv-stage{position:relative;flex:1;min-width:200px;border:1px solid #ddd;overflow:hidden;background:#fff}
.klv-stage canvas{display:block}
.klv-info{position:absolute;left:6px;top:4px;right:6px;height:34px;pointer-events:none;line-height:1.35;contain:strict}
.klv-info .klv-now{font-variant-numeric:tabular-nums;font-size:13px}
.klv-label{position:absolute;left:0;top:0;pointer-events:none;font-size:11px;font-weight:600;white-space:nowrap;
  text-shadow:0 0 3px #fff,0 0 3px #fff;will-change:transform}
.klv-label.klv-removed{color:#777!important;font-weight:400;font-style:italic}
.klv-label.klv-predicted{font-weight:400;font-variant-numeric:tabular-nums}
.klv-tip{position:absolute;pointer-events:none;background:rgba(255,255,255,.92);border:1px solid #bbb;
  padding:2px 5px;border-radius:3px;white-space:nowrap;display:none}
.klv-side{width:150px;display:flex;flex-direction:column;gap:4px}
.klv-side .klv-group{border:1px solid #e3e3e3;padding:4px;border-radius:3px}
.klv-side button{margin:1px}
.klv-key{display:flex;align-items:center;gap:4px;font-size:11px}
.klv-key span.klv-ramp{flex:1;height:8px;border-radius:2px}
.klv-help{color:#777;font-size:11px}
.klv-controls{display:flex;gap:6px;align-items:center;margin:4px 0}
.klv-controls input[type=range]{flex:1}
.klv-clock{font-variant-numeric:tabular-nums;width:9.5em;height:1.3em;contain:strict;white-space:nowrap}
.klv-wrap{position:relative;margin-top:2px;contain:layout paint}
.klv-panel{display:block;border:1px solid #eee;cursor:pointer}
.klv-cursor{position:absolute;left:0;top:0;width:1.5px;background:#000;pointer-events:none;will-change:transform}
`;

const SPEEDS = [0.1, 0.25, 0.5, 1, 1.5, 2, 4];
const BACKGROUND = 0xffffff;
const LABEL_COLUMN = 72; // px of joint names left of the timeline and speed panel
const SPEED_WINDOW = 10; // s shown by the speed panel
// Updates per second of the texts, slider and panel cursors while playing. They change in the
// same frames: the compositor redraws the union of what changed, so a cursor moved in every
// frame would widen each frame's redrawn area from the scene to the whole viewer.
const CHROME_HZ = 15;
const REMOVED_COLOUR = 0x8a8a8a; // removed (dependent) bells drawn in the scene on demand

// Joints are drawn as sphere impostors: one point each, shaded as a sphere in the fragment
// shader. One vertex per joint instead of hundreds per sphere: with WebGL drawn on the CPU
// (SwiftShader, no GPU) the spheres' vertices were most of a frame's cost.
const BALL_VERTEX = `
attribute float size;
attribute vec3 color;
uniform float scale;
varying vec3 vColor;
void main() {
  vColor = color;
  vec4 mv = modelViewMatrix * vec4(position, 1.0);
  gl_Position = projectionMatrix * mv;
  gl_PointSize = size > 0.0 ? max(2.0, 2.0 * size * scale / -mv.z) : 0.0;
}`;
const BALL_FRAGMENT = `
uniform float opacity;
varying vec3 vColor;
void main() {
  vec2 p = gl_PointCoord * 2.0 - 1.0;
  float d = dot(p, p);
  if (d > 1.0) discard;
  vec3 n = vec3(p.x, -p.y, sqrt(1.0 - d));
  float light = 0.62 + 0.38 * max(dot(n, normalize(vec3(-0.35, 0.55, 0.76))), 0.0);
  gl_FragColor = vec4(vColor * light, opacity);
  #include <colorspace_fragment>
}`;

/** Points drawn as shaded balls: `size` (world radius) and `color` per point. */
function balls(count, opacity) {
  const geometry = new BufferGeometry();
  geometry.setAttribute("position", new BufferAttribute(new Float32Array(3 * count), 3));
  geometry.setAttribute("color", new BufferAttribute(new Float32Array(3 * count), 3));
  geometry.setAttribute("size", new BufferAttribute(new Float32Array(count), 1));
  const material = new ShaderMaterial({
    uniforms: { scale: { value: 1 }, opacity: { value: opacity } },
    vertexShader: BALL_VERTEX,
    fragmentShader: BALL_FRAGMENT,
    transparent: opacity < 1,
    depthWrite: opacity >= 1,
  });
  const points = new Points(geometry, material);
  points.frustumCulled = false;
  return points;
}

/** Set point k of `balls` at (x, y, z) with world radius r and colour c. */
function setBall(points, k, x, y, z, r, c) {
  const a = points.geometry.attributes;
  a.position.array[3 * k] = x;
  a.position.array[3 * k + 1] = y;
  a.position.array[3 * k + 2] = z;
  a.size.array[k] = r;
  if (c) {
    a.color.array[3 * k] = c.r;
    a.color.array[3 * k + 1] = c.g;
    a.color.array[3 * k + 2] = c.b;
  }
}

function ballsChanged(points, count) {
  const a = points.geometry.attributes;
  a.position.needsUpdate = true;
  a.size.needsUpdate = true;
  a.color.needsUpdate = true;
  points.geometry.setDrawRange(0, count);
}

function setText(node, text) {
  if (node.textContent !== text) node.textContent = text;
}

function el(tag, className, parent) {
  const node = document.createElement(tag);
  if (className) node.className = className;
  if (parent) parent.appendChild(node);
  return node;
}

export class Viewer {
  /**
   * @param {HTMLElement} root  element to draw into (emptied)
   * @param {object} data  the payload of kinelab.viz.webgl.viewer_payload, positions and
   *   speed already decoded to Float32Array (see createViewer)
   * @param {object} options  {keyboardTarget, stageHeight, onPause(t)}
   */
  constructor(root, data, options = {}) {
    this.root = root;
    this.data = data;
    this.options = options;
    this.n = data.n;
    this.J = data.joints.length;
    this.rate = data.rate;
    this.t0 = data.t0;
    this.t1 = data.t0 + (data.n - 1) / data.rate;
    this.time = data.t0;
    this.playing = false;
    this.speedFactor = 1;
    this.loop = true;
    this.follow = !!data.follow;
    this.live = !!data.live; // a stream with no recording: setLive() brings the frames
    this.showRemoved = false;
    this.hovered = -1;
    this.dirty = true;
    this.stats = { rafFrames: 0, renders: 0, playingFrames: 0, playingMs: 0, drawMs: 0 };
    this.positions = data.positionsDecoded;
    this.speed = data.speedDecoded;
    this.bells = data.bells;
    this._buildDom();
    this._buildScene();
    this._computeBounds();
    this._placeFloor();
    this.setView(data.view || "front");
    this._layoutPanels();
    this._bind();
    this._lastNow = null;
    this._raf = requestAnimationFrame((now) => this._tick(now));
    if (data.autoplay && this.n > 1) this.setPlaying(true);
  }

  // ------------------------------------------------------------------ DOM
  _buildDom() {
    const root = this.root;
    root.replaceChildren();
    const box = el("div", "klv", root);
    box.tabIndex = 0;
    this.box = box;
    el("style", "", box).textContent = CSS;
    const title = el("div", "klv-title", box);
    const rule = this.data.rule ? ` · rule ${this.data.rule}` : "";
    title.textContent = `${this.data.title || "recording"}${rule}`;
    const main = el("div", "klv-main", box);
    this.stage = el("div", "klv-stage", main);
    this.stageHeight = this.options.stageHeight || 360;
    this.stage.style.height = `${this.stageHeight}px`;
    const info = el("div", "klv-info", this.stage);
    this.nowText = el("div", "klv-now", info);
    this.activeText = el("div", "", info);
    this.labelLayer = el("div", "", this.stage);
    this.tip = el("div", "klv-tip", this.stage);
    this.labels = [];
    this.removedLabels = [];
    this.predictedLabels = [];

    const side = el("div", "klv-side", main);
    const views = el("div", "klv-group", side);
    el("div", "", views).textContent = "view";
    this.viewButtons = {};
    for (const name of ["front", "side", "top"]) {
      const b = el("button", "", views);
      b.type = "button";
      b.textContent = name;
      b.addEventListener("click", () => this.setView(name));
      this.viewButtons[name] = b;
    }
    const follow = el("label", "", el("div", "", views));
    this.followBox = el("input", "", follow);
    this.followBox.type = "checkbox";
    this.followBox.checked = this.follow;
    follow.append(" follow the body");
    const show = el("div", "klv-group", side);
    const removed = el("label", "", el("div", "", show));
    this.removedBox = el("input", "", removed);
    this.removedBox.type = "checkbox";
    removed.append(" removed bells");
    removed.title = "show the bells removed as dependent: dashed on the timeline, grey in the scene";
    const key = el("div", "klv-key", show);
    el("span", "", key).textContent = "start";
    const ramp = el("span", "klv-ramp", key);
    ramp.style.background = `linear-gradient(to right, ${this.data.lut.join(",")})`;
    el("span", "", key).textContent = "end";
    if (this.data.subjects.length > 1) {
      const who = el("div", "klv-group", side);
      this.data.subjects.forEach((name, k) => {
        const row = el("div", "klv-key", who);
        const swatch = el("span", "", row);
        swatch.style.cssText = `width:10px;height:10px;background:${this.data.subject_colours[k]}`;
        el("span", "", row).textContent = name || `subject ${k + 1}`;
      });
    }
    el("div", "klv-help", side).textContent =
      "drag: rotate · wheel: zoom · right-drag: pan · Space: play/pause · ←/→: step · click a bell: jump";

    const controls = el("div", "klv-controls", box);
    this.playButton = el("button", "", controls);
    this.playButton.type = "button";
    this.playButton.textContent = "▶ play";
    const prev = el("button", "", controls);
    prev.type = "button";
    prev.textContent = "◀";
    prev.title = "previous frame";
    prev.addEventListener("click", () => this.step(-1));
    const next = el("button", "", controls);
    next.type = "button";
    next.textContent = "▶";
    next.title = "next frame";
    next.addEventListener("click", () => this.step(1));
    this.slider = el("input", "", controls);
    this.slider.type = "range";
    this.slider.min = String(this.t0);
    this.slider.max = String(this.t1);
    this.slider.step = String(1 / this.rate);
    this.slider.setAttribute("aria-label", "time (s)");
    this.clock = el("span", "klv-clock", controls);
    const speedLabel = el("label", "", controls);
    speedLabel.append("speed ");
    this.speedSelect = el("select", "", speedLabel);
    for (const s of SPEEDS) {
      const o = el("option", "", this.speedSelect);
      o.value = String(s);
      o.textContent = `${s}×`;
      if (s === 1) o.selected = true;
    }
    const loop = el("label", "", controls);
    this.loopBox = el("input", "", loop);
    this.loopBox.type = "checkbox";
    this.loopBox.checked = true;
    loop.append(" loop");

    const tw = el("div", "klv-wrap", box);
    this.timeline = el("canvas", "klv-panel", tw);
    this.timeline.setAttribute("aria-label", "timeline of kept bells");
    this.timeCursor = el("div", "klv-cursor", tw);
    const sw = el("div", "klv-wrap", box);
    this.speedPanel = el("canvas", "klv-panel", sw);
    this.speedPanel.setAttribute("aria-label", "joint speed");
    this.speedCursor = el("div", "klv-cursor", sw);
    if (this.data.live) {
      // live: no recording to play, seek or plot; the kernel's pushes move the time
      for (const node of [controls, tw, sw]) node.style.display = "none";
    }
  }

  // ------------------------------------------------------------------ scene
  _buildScene() {
    const d = this.data;
    const renderer = new WebGLRenderer({ antialias: false, preserveDrawingBuffer: false });
    renderer.setPixelRatio(Math.min(2, window.devicePixelRatio || 1));
    renderer.setClearColor(BACKGROUND, 1);
    this.stage.prepend(renderer.domElement);
    this.renderer = renderer;
    this.canvas = renderer.domElement;
    const scene = new Scene();
    this.scene = scene;
    scene.add(new AmbientLight(0xffffff, 1.6));
    const sun = new DirectionalLight(0xffffff, 1.8);
    sun.position.set(2, -3, 5);
    scene.add(sun);
    const camera = new PerspectiveCamera(35, 1, 0.01, 2000);
    camera.up.set(0, 0, 1);
    this.camera = camera;
    this.controls = new OrbitControls(camera, renderer.domElement);
    this.controls.enableDamping = false;
    this.controls.addEventListener("change", () => {
      this.dirty = true;
    });

    this.jointBalls = balls(this.J, 1);
    scene.add(this.jointBalls);
    // joints in a removed (dependent) bell, when asked: translucent grey, sized by the bell
    this.removedBalls = balls(this.J, 0.45);
    this.removedBalls.renderOrder = 1; // after the opaque scene
    this.removedBalls.geometry.setDrawRange(0, 0);
    scene.add(this.removedBalls);
    this.removedColour = new Color(REMOVED_COLOUR);
    this.E = d.edges.length;
    this.boneMesh = new InstancedMesh(
      new CylinderGeometry(1, 1, 1, 8, 1, true),
      new MeshLambertMaterial({ color: 0xffffff }),
      Math.max(1, this.E),
    );
    this.boneMesh.frustumCulled = false;
    this.boneMesh.count = this.E;
    const c = new Color();
    d.edges.forEach(([a], k) => {
      this.boneMesh.setColorAt(k, c.set(d.subject_colours[d.subject[a]]));
    });
    if (this.E) this.boneMesh.instanceColor.needsUpdate = true;
    scene.add(this.boneMesh);

    this.trailPoints = Math.max(2, Math.min(24, Math.round((d.trail || 0) * this.rate) + 1));
    this.trailStride = Math.max(1, Math.round(((d.trail || 0) * this.rate) / (this.trailPoints - 1)));
    const segs = this.J * (this.trailPoints - 1);
    const trailGeo = new BufferGeometry();
    trailGeo.setAttribute("position", new BufferAttribute(new Float32Array(segs * 6), 3));
    trailGeo.setAttribute("color", new BufferAttribute(new Float32Array(segs * 6), 3));
    trailGeo.setDrawRange(0, 0);
    this.trail = new LineSegments(trailGeo, new LineBasicMaterial({ vertexColors: true }));
    this.trail.frustumCulled = false;
    scene.add(this.trail);

    // predicted landing points: a 3-D cross each (three segments), in the joint's colour
    this.predictionCapacity = Math.max(1, 2 * this.J);
    this._predicted = new Int32Array(this.predictionCapacity);
    this._predictedCount = 0;
    const crossGeo = new BufferGeometry();
    crossGeo.setAttribute("position", new BufferAttribute(new Float32Array(this.predictionCapacity * 18), 3));
    crossGeo.setAttribute("color", new BufferAttribute(new Float32Array(this.predictionCapacity * 18), 3));
    crossGeo.setDrawRange(0, 0);
    this.crosses = new LineSegments(crossGeo, new LineBasicMaterial({ vertexColors: true }));
    this.crosses.frustumCulled = false;
    scene.add(this.crosses);
    this.predictions = d.predictions && d.predictions.emitted_at ? d.predictions : null;

    this.jointColours = d.colours.map((h) => new Color(h));
    this.lut = d.lut.map((h) => new Color(h));
    this.grey = new Color(d.grey);
    this.propColour = new Color(0xd0d0d0);
    this.subjectGrey = d.subject_colours.map((h, k) =>
      k === 0 ? this.grey.clone() : new Color(h).lerp(new Color(0xffffff), 0.35),
    );
    this._m = new Matrix4();
    this._q = new Quaternion();
    this._v = new Vector3();
    this._w = new Vector3();
    this._s = new Vector3();
    this._yAxis = new Vector3(0, 1, 0);
    this._c = new Color();
    this._bg = new Color(BACKGROUND);
    this._mid = new Vector3();
    this._dir = new Vector3();
    this._delta = new Vector3();
  }

  _computeBounds() {
    const { n, J } = this;
    const P = this.positions;
    const lo = [Infinity, Infinity, Infinity];
    const hi = [-Infinity, -Infinity, -Infinity];
    let poseHeight = 0;
    for (let j = 0; j < J; j++) {
      if (this.data.prop[j] && !this.data.prop.every(Boolean)) continue;
      for (let k = 0; k < 3; k++) {
        const base = (3 * j + k) * n;
        for (let i = 0; i < n; i++) {
          const v = P[base + i];
          if (v < lo[k]) lo[k] = v;
          if (v > hi[k]) hi[k] = v;
        }
      }
    }
    for (let k = 0; k < 3; k++) {
      if (!Number.isFinite(lo[k])) {
        lo[k] = -1;
        hi[k] = 1;
      }
    }
    // height of one pose: the spread of z at the middle frame (at least 0.5 m)
    const mid = Math.floor(n / 2);
    let zlo = Infinity;
    let zhi = -Infinity;
    for (let j = 0; j < J; j++) {
      const z = P[(3 * j + 2) * n + mid];
      if (z < zlo) zlo = z;
      if (z > zhi) zhi = z;
    }
    poseHeight = Number.isFinite(zhi - zlo) ? zhi - zlo : hi[2] - lo[2];
    this.lo = lo;
    this.hi = hi;
    this.poseSize = Math.max(0.5, poseHeight);
    this.centre = new Vector3((lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, (lo[2] + hi[2]) / 2);
    const extent = Math.hypot(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]);
    this.extent = Math.max(0.5, extent);
    this.radius = Math.max(0.008, 0.011 * this.poseSize);
  }

  _placeFloor() {
    const span = Math.max(this.hi[0] - this.lo[0], this.hi[1] - this.lo[1]) + this.poseSize;
    const cell = span > 8 ? 1 : 0.5;
    const cells = Math.max(4, Math.ceil(span / cell));
    const grid = new GridHelper(cells * cell, cells, 0xcccccc, 0xe6e6e6);
    grid.rotation.x = Math.PI / 2; // GridHelper lies in xz; the viewer's floor is xy (z up)
    grid.position.set(this.centre.x, this.centre.y, this.lo[2]);
    if (this.floor) {
      this.scene.remove(this.floor);
      this.floor.geometry.dispose();
      this.floor.material.dispose();
    }
    this.floor = grid;
    this.scene.add(grid);
  }

  _target(frame, out = new Vector3()) {
    if (!this.follow) return out.copy(this.centre);
    const P = this.positions;
    const n = this.n;
    let sx = 0;
    let sy = 0;
    let count = 0;
    for (let j = 0; j < this.J; j++) {
      if (this.data.prop[j]) continue;
      const x = P[3 * j * n + frame];
      const y = P[(3 * j + 1) * n + frame];
      if (Number.isFinite(x) && Number.isFinite(y)) {
        sx += x;
        sy += y;
        count++;
      }
    }
    if (!count) return out.copy(this.controls.target);
    return out.set(sx / count, sy / count, this.centre.z);
  }

  /** Put the camera on a named view ("front", "side", "top", ...) of the payload. */
  setView(name) {
    const angles = this.data.views[name];
    if (!angles) return;
    this.viewName = name;
    const target = this._target(this.frame());
    const size = this.follow ? this.poseSize : Math.max(this.poseSize, 0.75 * this.extent);
    const dist = (0.62 * size) / Math.tan((35 * Math.PI) / 360);
    const [x, y, z] = viewVector(angles[0], angles[1]);
    this.controls.target.copy(target);
    this.camera.position.set(target.x + dist * x, target.y + dist * y, target.z + dist * z);
    this.camera.lookAt(target);
    this.controls.update();
    for (const [k, b] of Object.entries(this.viewButtons)) b.style.fontWeight = k === name ? "700" : "";
    this.dirty = true;
  }

  // ------------------------------------------------------------------ state
  frame() {
    return frameAt(this.time, this.t0, this.rate, this.n);
  }

  seek(t) {
    this.time = Math.min(this.t1, Math.max(this.t0, Number(t)));
    this.dirty = true;
  }

  step(k) {
    if (this.live) return; // the stream moves the time
    this.setPlaying(false);
    this.seek(this.t0 + (this.frame() + k) / this.rate);
    this._paused();
  }

  setPlaying(on) {
    on = !!on && this.n > 1 && !this.live;
    if (on && this.time >= this.t1) this.time = this.t0;
    this.playing = on;
    this._lastNow = null;
    this.playButton.textContent = on ? "❚❚ pause" : "▶ play";
    if (!on) this._paused();
    this.dirty = true;
  }

  _paused() {
    if (this.options.onPause) this.options.onPause(this.time);
  }

  setBells(bells) {
    this.bells = bells;
    this._layoutPanels();
    this.dirty = true;
  }

  /** Replace the predictions (kinelab.viz.webgl.predictions_payload; null or {} for none). */
  setPredictions(predictions) {
    this.predictions = predictions && predictions.emitted_at ? predictions : null;
    this.dirty = true;
  }

  /**
   * A live stream's update (kinelab.viz.widgets.LiveAttention.for_stream): `state` the `live`
   * trait (time, frames, views, bells in progress, predictions), `raw` the `frames` trait
   * (binary float32 positions of the recent frames). The viewer shows the last frame.
   */
  setLive(state, raw) {
    if (!this.live || !state || !Number.isFinite(state.time)) return;
    liveFrames(raw, state.frames | 0, this.J, this.n, this.positions);
    this.t1 = state.time;
    this.t0 = state.time - (this.n - 1) / this.rate;
    this.time = this.t1;
    if (state.bells && state.bells.start) this.bells = state.bells;
    this.predictions = state.predictions && state.predictions.emitted_at ? state.predictions : null;
    if (state.views) this.data.views = state.views;
    this.liveUpdates = (this.liveUpdates || 0) + 1;
    if (!this._liveBounded) {
      // the first frame with a point: the stage, floor and camera around the body
      const P = this.positions;
      let seen = false;
      for (let c = 0; c < 3 * this.J && !seen; c++) seen = Number.isFinite(P[c * this.n + this.n - 1]);
      if (seen) {
        this._computeBounds();
        this._placeFloor();
        this.setView(this.viewName || this.data.view || "front");
        this._layoutPanels();
        this._liveBounded = true;
      }
    }
    this.dirty = true;
  }

  setSpeed(decoded) {
    this.speed = decoded;
    this._speedPage = null;
    this._speedKey = null;
    this.dirty = true;
  }

  // ------------------------------------------------------------------ events
  _bind() {
    this.playButton.addEventListener("click", () => this.setPlaying(!this.playing));
    this.slider.addEventListener("input", () => {
      this._sliderAt = null; // moved by hand: set it again when the time next changes
      this.setPlaying(false);
      this.seek(Number(this.slider.value));
    });
    this.speedSelect.addEventListener("change", () => {
      this.speedFactor = Number(this.speedSelect.value);
    });
    this.loopBox.addEventListener("change", () => {
      this.loop = this.loopBox.checked;
    });
    this.followBox.addEventListener("change", () => {
      this.follow = this.followBox.checked;
      this.setView(this.viewName || "front");
    });
    this.removedBox.addEventListener("change", () => {
      this.showRemoved = this.removedBox.checked;
      this._layoutPanels();
      this.dirty = true;
    });
    const onKey = (e) => {
      const tag = e.target && e.target.tagName;
      if (tag === "SELECT" || tag === "INPUT" || tag === "TEXTAREA") {
        if (e.key === " " && e.target.type !== "range") return;
      }
      if (e.key === " ") {
        e.preventDefault();
        e.stopPropagation();
        this.setPlaying(!this.playing);
      } else if (e.key === "ArrowLeft" || e.key === "ArrowRight") {
        e.preventDefault();
        e.stopPropagation();
        this.step(e.key === "ArrowLeft" ? -1 : 1);
      }
    };
    (this.options.keyboardTarget || this.box).addEventListener("keydown", onKey);
    this.box.addEventListener("pointerdown", () => this.box.focus({ preventScroll: true }));
    this.canvas.addEventListener("pointermove", (e) => this._hover(e));
    this.canvas.addEventListener("pointerleave", () => {
      this.hovered = -1;
      this.tip.style.display = "none";
    });
    this.timeline.addEventListener("click", (e) => this._clickTimeline(e));
    this.speedPanel.addEventListener("click", (e) => {
      const r = this.speedPanel.getBoundingClientRect();
      const [a, b] = this._speedWindow();
      const x = e.clientX - r.left - LABEL_COLUMN;
      if (x >= 0) {
        this.setPlaying(false);
        this.seek(a + (x / (r.width - LABEL_COLUMN - 4)) * (b - a));
        this._paused();
      }
    });
    this._resize = new ResizeObserver(() => this._layoutPanels());
    this._resize.observe(this.box);
  }

  _hover(e) {
    const r = this.canvas.getBoundingClientRect();
    const x = e.clientX - r.left;
    const y = e.clientY - r.top;
    // the nearest drawn joint whose ball (plus 3 px) is under the pointer
    const a = this.jointBalls.geometry.attributes;
    const pixels = r.height / (2 * Math.tan((this.camera.fov * Math.PI) / 360));
    let best = -1;
    let bestDepth = Infinity;
    for (let j = 0; j < this.J; j++) {
      const size = a.size.array[j];
      if (!(size > 0)) continue;
      const v = this._w.set(a.position.array[3 * j], a.position.array[3 * j + 1], a.position.array[3 * j + 2]);
      const depth = v.distanceTo(this.camera.position);
      v.project(this.camera);
      const px = ((v.x + 1) / 2) * r.width;
      const py = ((1 - v.y) / 2) * r.height;
      const reach = Math.max(1, (size * pixels) / depth) + 3;
      if (Math.hypot(px - x, py - y) <= reach && depth < bestDepth) {
        best = j;
        bestDepth = depth;
      }
    }
    this.hovered = best;
    this._tipAt = [e.clientX - r.left, e.clientY - r.top];
    this.dirty = true;
  }

  _clickTimeline(e) {
    const r = this.timeline.getBoundingClientRect();
    const x = e.clientX - r.left;
    const y = e.clientY - r.top;
    const rows = this._rows;
    if (!rows || x < LABEL_COLUMN) return;
    const t = this._xToTime(x, r.width);
    const row = Math.floor((y - 4) / this._rowHeight);
    this.setPlaying(false);
    if (row >= 0 && row < rows.length) {
      const slack = (4 / (r.width - LABEL_COLUMN)) * (this.t1 - this.t0);
      const b = bellAt(this.bells, rows[row], t, this.showRemoved, slack);
      if (b >= 0) {
        this.seek(this.bells.start[b]);
        this._paused();
        return;
      }
    }
    this.seek(t);
    this._paused();
  }

  // ------------------------------------------------------------------ panels
  _xToTime(x, width) {
    return this.t0 + ((x - LABEL_COLUMN) / (width - LABEL_COLUMN - 4)) * (this.t1 - this.t0 || 1);
  }

  _timeToX(t, width) {
    return LABEL_COLUMN + ((t - this.t0) / (this.t1 - this.t0 || 1)) * (width - LABEL_COLUMN - 4);
  }

  _layoutPanels() {
    const width = Math.max(320, Math.floor(this.box.clientWidth || 900));
    const stageWidth = Math.max(200, width - 156);
    const ratio = Math.min(2, window.devicePixelRatio || 1);
    this.renderer.setPixelRatio(ratio); // again: a browser zoom changes devicePixelRatio
    this.renderer.setSize(stageWidth, this.stageHeight, false);
    // One drawing-buffer pixel per screen pixel, so nearest-neighbour compositing shows the same
    // picture as smoothing; a browser compositing in software (no GPU) copies it much faster.
    this.canvas.style.imageRendering = ratio === (window.devicePixelRatio || 1) ? "pixelated" : "";
    this.canvas.style.width = `${stageWidth}px`;
    this._stageWidth = stageWidth;
    this.canvas.style.height = `${this.stageHeight}px`;
    this.camera.aspect = stageWidth / this.stageHeight;
    this.camera.updateProjectionMatrix();
    // ball radius in drawing-buffer pixels = world radius * scale / depth
    const scale = (this.stageHeight * ratio) / (2 * Math.tan((this.camera.fov * Math.PI) / 360));
    this.jointBalls.material.uniforms.scale.value = scale;
    this.removedBalls.material.uniforms.scale.value = scale;
    this._rows = timelineRows(this.bells, this.J, this.showRemoved);
    this._rowHeight = this._rows.length > 12 ? Math.max(6, Math.floor(132 / this._rows.length)) : 11;
    const th = Math.max(40, this._rows.length * this._rowHeight + 20);
    for (const [canvas, h] of [
      [this.timeline, th],
      [this.speedPanel, 84],
    ]) {
      canvas.width = Math.round(width * ratio);
      canvas.height = Math.round(h * ratio);
      canvas.style.width = `${width}px`;
      canvas.style.height = `${h}px`;
    }
    this._panelWidth = width;
    this._ratio = ratio;
    this._drawTimelineStatic();
    this._speedPage = null;
    this._speedKey = null;
    this.dirty = true;
  }

  _drawTimelineStatic() {
    const w = this._panelWidth;
    const h = this.timeline.height / this._ratio;
    const off = document.createElement("canvas");
    off.width = this.timeline.width;
    off.height = this.timeline.height;
    const ctx = off.getContext("2d");
    ctx.scale(this._ratio, this._ratio);
    ctx.font = "10px system-ui,sans-serif";
    ctx.textBaseline = "middle";
    const rows = this._rows;
    const rh = this._rowHeight;
    const b = this.bells;
    rows.forEach((j, r) => {
      const y = 4 + r * rh;
      if (r % 2 === 0) {
        ctx.fillStyle = "#f7f7f7";
        ctx.fillRect(LABEL_COLUMN, y, w - LABEL_COLUMN - 4, rh);
      }
      ctx.fillStyle = "#333";
      ctx.textAlign = "right";
      if (rh >= 8) ctx.fillText(this.data.joints[j], LABEL_COLUMN - 4, y + rh / 2, LABEL_COLUMN - 6);
    });
    const rowOf = new Map(rows.map((j, r) => [j, r]));
    for (let k = 0; k < b.start.length; k++) {
      const r = rowOf.get(b.joint[k]);
      if (r === undefined) continue;
      const x0 = this._timeToX(b.start[k], w);
      const x1 = Math.max(x0 + 1, this._timeToX(b.end[k], w));
      const y = 4 + r * rh + 1;
      if (b.kept[k]) {
        ctx.fillStyle = this.data.colours[b.joint[k]];
        ctx.fillRect(x0, y, x1 - x0, rh - 2);
      } else if (this.showRemoved) {
        ctx.strokeStyle = "#999";
        ctx.setLineDash([2, 2]);
        ctx.strokeRect(x0 + 0.5, y + 0.5, x1 - x0 - 1, rh - 3);
        ctx.setLineDash([]);
      }
    }
    // time axis
    ctx.fillStyle = "#555";
    ctx.textAlign = "center";
    const span = this.t1 - this.t0;
    const tick = [0.5, 1, 2, 5, 10, 20, 30, 60, 120, 300, 600].find((s) => span / s <= 12) || 1200;
    const yAxis = 4 + rows.length * rh + 8;
    for (let t = Math.ceil(this.t0 / tick) * tick; t <= this.t1 + 1e-9; t += tick) {
      ctx.fillText(`${+t.toFixed(2)}`, this._timeToX(t, w), Math.min(h - 5, yAxis));
    }
    ctx.textAlign = "right";
    ctx.fillText("time (s)", LABEL_COLUMN - 4, Math.min(h - 5, yAxis));
    this._timelineImage = off;
  }

  _speedWindow() {
    const span = this.t1 - this.t0;
    if (span <= SPEED_WINDOW) return [this.t0, this.t1];
    const page = Math.floor((this.time - this.t0) / (SPEED_WINDOW / 2));
    const a = Math.min(this.t1 - SPEED_WINDOW, this.t0 + Math.max(0, page - 0.5) * (SPEED_WINDOW / 2));
    return [Math.max(this.t0, a), Math.max(this.t0, a) + SPEED_WINDOW];
  }

  _speedLine(ctx, j, a, b, w, h, top) {
    const S = this.speed;
    const n = this.n;
    const i0 = frameAt(a, this.t0, this.rate, n);
    const i1 = frameAt(b, this.t0, this.rate, n);
    const px = w - LABEL_COLUMN - 4;
    const stride = Math.max(1, Math.floor((i1 - i0) / px));
    ctx.beginPath();
    let pen = false;
    for (let i = i0; i <= i1; i += stride) {
      const v = S[j * n + i];
      if (!Number.isFinite(v)) {
        pen = false;
        continue;
      }
      const x = LABEL_COLUMN + ((this.t0 + i / this.rate - a) / (b - a || 1)) * px;
      const y = h - 12 - (Math.min(v, top) / top) * (h - 18);
      if (pen) ctx.lineTo(x, y);
      else ctx.moveTo(x, y);
      pen = true;
    }
    ctx.stroke();
  }

  _drawSpeedStatic(a, b) {
    const w = this._panelWidth;
    const h = this.speedPanel.height / this._ratio;
    const off = document.createElement("canvas");
    off.width = this.speedPanel.width;
    off.height = this.speedPanel.height;
    const ctx = off.getContext("2d");
    ctx.scale(this._ratio, this._ratio);
    const rows = this._rows.length ? this._rows : [...Array(this.J).keys()];
    let top = 0.2;
    for (const k of this.bells.peak.keys()) if (this.bells.kept[k]) top = Math.max(top, this.bells.peak[k]);
    top *= 1.1;
    this._speedTop = top;
    ctx.font = "10px system-ui,sans-serif";
    ctx.fillStyle = "#333";
    ctx.textAlign = "right";
    ctx.textBaseline = "middle";
    ctx.fillText("speed", LABEL_COLUMN - 4, 10);
    ctx.fillText(`${top.toFixed(2)} m/s`, LABEL_COLUMN - 4, 24);
    ctx.fillText("0", LABEL_COLUMN - 4, h - 12);
    ctx.textAlign = "center";
    ctx.fillStyle = "#555";
    const tick = [0.5, 1, 2, 5].find((s) => (b - a) / s <= 12) || 10;
    for (let t = Math.ceil(a / tick) * tick; t <= b + 1e-9; t += tick) {
      ctx.fillText(`${+t.toFixed(2)}`, LABEL_COLUMN + ((t - a) / (b - a || 1)) * (w - LABEL_COLUMN - 4), h - 4);
    }
    ctx.globalAlpha = 0.3;
    ctx.lineWidth = 1;
    for (const j of rows) {
      ctx.strokeStyle = this.data.colours[j];
      this._speedLine(ctx, j, a, b, w, h, top);
    }
    ctx.globalAlpha = 1;
    this._speedImage = off;
    this._speedPage = `${a}:${b}`;
  }

  _drawPanels(active) {
    const w = this._panelWidth;
    const r = this._ratio;
    // timeline: drawn once per layout; its cursor is a moved element (no repaint)
    if (this._timelineShown !== this._timelineImage) {
      const ctx = this.timeline.getContext("2d");
      ctx.setTransform(1, 0, 0, 1, 0, 0);
      ctx.clearRect(0, 0, this.timeline.width, this.timeline.height);
      ctx.drawImage(this._timelineImage, 0, 0);
      this._timelineShown = this._timelineImage;
      this.timeCursor.style.height = `${this._rows.length * this._rowHeight + 6}px`;
    }
    this.timeCursor.style.transform = `translate(${this._timeToX(this.time, w).toFixed(1)}px,2px)`;
    // speed panel: faint lines of the page, the active and hovered joints bold; redrawn only
    // when the page, the active joints or the hovered joint change
    const [a, b] = this._speedWindow();
    const h = this.speedPanel.height / r;
    const key = `${a}:${b}|${active.join(",")}|${this.hovered}`;
    if (this._speedPage !== `${a}:${b}`) this._drawSpeedStatic(a, b);
    if (this._speedKey !== key) {
      const ctx = this.speedPanel.getContext("2d");
      ctx.setTransform(1, 0, 0, 1, 0, 0);
      ctx.clearRect(0, 0, this.speedPanel.width, this.speedPanel.height);
      ctx.drawImage(this._speedImage, 0, 0);
      ctx.scale(r, r);
      ctx.lineWidth = 2;
      const bold = this.hovered >= 0 && !active.includes(this.hovered) ? [...active, this.hovered] : active;
      for (const j of bold) {
        ctx.strokeStyle = this.data.colours[j];
        this._speedLine(ctx, j, a, b, w, h, this._speedTop);
      }
      this._speedKey = key;
      this.speedCursor.style.height = `${h - 12}px`;
    }
    const xs = LABEL_COLUMN + ((this.time - a) / (b - a || 1)) * (w - LABEL_COLUMN - 4);
    this.speedCursor.style.transform = `translate(${xs.toFixed(1)}px,2px)`;
  }

  // ------------------------------------------------------------------ drawing
  _tick(now) {
    this.stats.rafFrames++;
    if (this.playing) {
      if (this._lastNow !== null) {
        const dt = (now - this._lastNow) / 1000;
        this.stats.playingFrames++;
        this.stats.playingMs += now - this._lastNow;
        let t = this.time + dt * this.speedFactor;
        if (t > this.t1) {
          if (this.loop) t = this.t0 + ((t - this.t0) % (this.t1 - this.t0 + 1 / this.rate));
          else {
            t = this.t1;
            this.time = t;
            this.setPlaying(false);
          }
        }
        this.time = t;
      }
      this._lastNow = now;
      // a new picture only when the shown frame changes (playing slower than the data rate)
      if (this.frame() !== this._drawnFrame) this.dirty = true;
    }
    if (this.dirty) {
      const start = performance.now();
      this.draw();
      this.stats.drawMs += performance.now() - start;
    } else if (this._chromePending) this._drawChrome(performance.now());
    this._raf = requestAnimationFrame((t) => this._tick(t));
  }

  draw() {
    this.dirty = false;
    this.stats.renders++;
    const d = this.data;
    const { n, J } = this;
    const P = this.positions;
    const i = this.frame();
    this._drawnFrame = i;
    const state = bellState(this.bells, this.t0 + i / this.rate, J);
    if (this.follow) {
      const delta = this._target(i, this._delta).sub(this.controls.target);
      if (delta.lengthSq() > 0) {
        this.controls.target.add(delta);
        this.camera.position.add(delta);
        this.controls.update();
      }
    }
    const m = this._m;
    const c = this._c;
    const active = [];
    for (let j = 0; j < J; j++) {
      const x = P[3 * j * n + i];
      const y = P[(3 * j + 1) * n + i];
      const z = P[(3 * j + 2) * n + i];
      const w = state.weight[j];
      let r = this.radius;
      if (!(Number.isFinite(x) && Number.isFinite(y) && Number.isFinite(z))) {
        setBall(this.jointBalls, j, 0, 0, 0, 0, null);
        continue;
      }
      if (w >= 0) {
        r = this.radius * (2.2 + 2.6 * w);
        c.copy(this.lut[Math.round(Math.min(1, Math.max(0, state.progress[j])) * (this.lut.length - 1))]);
        active.push(j);
      } else if (d.prop[j]) {
        c.copy(this.propColour);
        r = this.radius * 0.8;
      } else {
        c.copy(this.subjectGrey[d.subject[j]]);
      }
      if (j === this.hovered) r *= 1.3;
      setBall(this.jointBalls, j, x, y, z, r, c);
    }
    ballsChanged(this.jointBalls, J);

    // removed (dependent) bells, on demand: joints in one and in no kept bell
    const removed = [];
    if (this.showRemoved) {
      const gone = bellState(this.bells, this.t0 + i / this.rate, J, true);
      for (let j = 0; j < J; j++) {
        if (gone.weight[j] < 0 || state.weight[j] >= 0) continue;
        const x = P[3 * j * n + i];
        const y = P[(3 * j + 1) * n + i];
        const z = P[(3 * j + 2) * n + i];
        if (!(Number.isFinite(x) && Number.isFinite(y) && Number.isFinite(z))) continue;
        const r = this.radius * (2.2 + 2.6 * gone.weight[j]);
        setBall(this.removedBalls, removed.length, x, y, z, r, this.removedColour);
        removed.push(j);
      }
    }
    ballsChanged(this.removedBalls, removed.length);

    // bones: cylinders from joint a to joint b
    const a3 = this._v;
    const b3 = this._w;
    for (let k = 0; k < this.E; k++) {
      const [a, b] = d.edges[k];
      a3.set(P[3 * a * n + i], P[(3 * a + 1) * n + i], P[(3 * a + 2) * n + i]);
      b3.set(P[3 * b * n + i], P[(3 * b + 1) * n + i], P[(3 * b + 2) * n + i]);
      const len = a3.distanceTo(b3);
      if (!Number.isFinite(len) || len === 0) {
        m.makeScale(0, 0, 0);
      } else {
        const mid = this._mid.addVectors(a3, b3).multiplyScalar(0.5);
        const dir = this._dir.subVectors(b3, a3).divideScalar(len);
        this._q.setFromUnitVectors(this._yAxis, dir);
        this._s.set(this.radius * 0.45, len, this.radius * 0.45);
        m.compose(mid, this._q, this._s);
      }
      this.boneMesh.setMatrixAt(k, m);
    }
    this.boneMesh.instanceMatrix.needsUpdate = true;

    // trails of the active joints, fading into the background
    const pos = this.trail.geometry.attributes.position.array;
    const col = this.trail.geometry.attributes.color.array;
    let v = 0;
    if (d.trail > 0) {
      const bg = this._bg;
      for (const j of active) {
        let prev = -1;
        for (let s = this.trailPoints - 1; s >= 0; s--) {
          const f = i - s * this.trailStride;
          if (f < 0) continue;
          if (prev >= 0 && Number.isFinite(P[3 * j * n + f]) && Number.isFinite(P[3 * j * n + prev])) {
            for (let end = 0; end < 2; end++) {
              const q = end ? f : prev;
              const fade = (s + 1 - end) / this.trailPoints;
              pos[3 * v] = P[3 * j * n + q];
              pos[3 * v + 1] = P[(3 * j + 1) * n + q];
              pos[3 * v + 2] = P[(3 * j + 2) * n + q];
              c.copy(this.jointColours[j]).lerp(bg, fade * 0.85);
              col[3 * v] = c.r;
              col[3 * v + 1] = c.g;
              col[3 * v + 2] = c.b;
              v++;
            }
          }
          prev = f;
        }
      }
    }
    this.trail.geometry.setDrawRange(0, v);
    this.trail.geometry.attributes.position.needsUpdate = true;
    this.trail.geometry.attributes.color.needsUpdate = true;

    // predicted landing points of the movements past their peak and not yet ended
    const now = this.t0 + i / this.rate;
    const shown = activePredictions(this.predictions, now, this._predicted);
    if (shown || this._predictedCount) {
      const cpos = this.crosses.geometry.attributes.position.array;
      const ccol = this.crosses.geometry.attributes.color.array;
      const arm = this.radius * 2.5;
      const where = this.predictions ? this.predictions.position : null;
      for (let k = 0; k < shown; k++) {
        const q = this._predicted[k];
        const p = where[q];
        const colour = this.jointColours[this.predictions.joint[q]];
        for (let axis = 0; axis < 3; axis++) {
          for (let end = 0; end < 2; end++) {
            const o = 18 * k + 6 * axis + 3 * end;
            cpos[o] = p[0];
            cpos[o + 1] = p[1];
            cpos[o + 2] = p[2];
            cpos[o + axis] += end ? arm : -arm;
            ccol[o] = colour.r;
            ccol[o + 1] = colour.g;
            ccol[o + 2] = colour.b;
          }
        }
      }
      this.crosses.geometry.setDrawRange(0, 6 * shown);
      this.crosses.geometry.attributes.position.needsUpdate = true;
      this.crosses.geometry.attributes.color.needsUpdate = true;
    }
    this._predictedCount = shown;

    this.renderer.render(this.scene, this.camera);

    // labels of the active joints (text only), hover tip, clock, timeline and speed panel
    const width = this._stageWidth;
    const height = this.stageHeight;
    active.forEach((j, k) => {
      let label = this.labels[k];
      if (!label) {
        label = el("div", "klv-label", this.labelLayer);
        this.labels.push(label);
      }
      const p = this._v.set(P[3 * j * n + i], P[(3 * j + 1) * n + i], P[(3 * j + 2) * n + i]).project(this.camera);
      if (label.style.display) label.style.display = "";
      const lx = (((p.x + 1) / 2) * width + 8).toFixed(1);
      const ly = (((1 - p.y) / 2) * height - 7).toFixed(1);
      label.style.transform = `translate(${lx}px,${ly}px)`;
      if (label.textContent !== d.joints[j]) {
        label.textContent = d.joints[j];
        label.style.color = d.colours[j];
      }
    });
    for (let k = active.length; k < this.labels.length; k++) {
      if (this.labels[k].style.display !== "none") this.labels[k].style.display = "none";
    }
    removed.forEach((j, k) => {
      let label = this.removedLabels[k];
      if (!label) {
        label = el("div", "klv-label klv-removed", this.labelLayer);
        this.removedLabels.push(label);
      }
      const p = this._v.set(P[3 * j * n + i], P[(3 * j + 1) * n + i], P[(3 * j + 2) * n + i]).project(this.camera);
      if (label.style.display) label.style.display = "";
      label.style.transform = `translate(${(((p.x + 1) / 2) * width + 8).toFixed(1)}px,${(((1 - p.y) / 2) * height - 7).toFixed(1)}px)`;
      setText(label, d.joints[j]);
    });
    for (let k = removed.length; k < this.removedLabels.length; k++) {
      if (this.removedLabels[k].style.display !== "none") this.removedLabels[k].style.display = "none";
    }
    this.removedJoints = removed;
    if (this.hovered >= 0) {
      const s = this.speed[this.hovered * n + i];
      this.tip.textContent = `${d.joints[this.hovered]}${d.subjects.length > 1 && d.subject[this.hovered] >= 0 ? ` (${d.subjects[d.subject[this.hovered]]})` : ""} · ${Number.isFinite(s) ? s.toFixed(2) : "–"} m/s`;
      this.tip.style.display = "block";
      this.tip.style.left = `${this._tipAt[0] + 12}px`;
      this.tip.style.top = `${this._tipAt[1] + 8}px`;
    } else if (this.tip.style.display !== "none") this.tip.style.display = "none";
    this.activeJoints = active;
    this._chromePending = true;
    this._drawChrome(performance.now());
  }

  /** Labels of the predicted landing points: the joint and the time left (with the chrome). */
  _drawPredictedLabels(now) {
    const d = this.data;
    const shown = this._predictedCount;
    const width = this._stageWidth;
    const height = this.stageHeight;
    for (let k = 0; k < shown; k++) {
      const q = this._predicted[k];
      const j = this.predictions.joint[q];
      let label = this.predictedLabels[k];
      if (!label) {
        label = el("div", "klv-label klv-predicted", this.labelLayer);
        this.predictedLabels.push(label);
      }
      const p = this.predictions.position[q];
      const s = this._v.set(p[0], p[1], p[2]).project(this.camera);
      if (label.style.display) label.style.display = "";
      label.style.transform = `translate(${(((s.x + 1) / 2) * width + 8).toFixed(1)}px,${(((1 - s.y) / 2) * height + 2).toFixed(1)}px)`;
      setText(label, `${d.joints[j]} ${timeLeft(this.predictions.predicted_end[q], now)}`);
      if (label.kinelabJoint !== j) {
        label.kinelabJoint = j;
        label.style.color = d.colours[j];
      }
    }
    for (let k = shown; k < this.predictedLabels.length; k++) {
      if (this.predictedLabels[k].style.display !== "none") this.predictedLabels[k].style.display = "none";
    }
  }

  /** Texts, slider and panel cursors of the drawn frame: at most CHROME_HZ a second while playing. */
  _drawChrome(now) {
    if (this.playing && now - (this._chromeAt || 0) < 1000 / CHROME_HZ) return;
    this._chromeAt = now;
    this._chromePending = false;
    const d = this.data;
    const active = this.activeJoints;
    const t = this.t0 + this._drawnFrame / this.rate;
    setText(this.nowText, `t = ${formatTime(t)}`);
    setText(this.activeText, active.length ? `attention: ${active.map((j) => d.joints[j]).join(", ")}` : "");
    setText(this.clock, `${formatTime(t)} / ${formatTime(this.t1)}`);
    this._drawPredictedLabels(t);
    if (this.live) return; // no slider, timeline or speed panel for a stream
    if (document.activeElement !== this.slider && this._sliderAt !== t) {
      this.slider.value = String(t);
      this._sliderAt = t;
    }
    this._drawPanels(active);
  }

  /** State for tests and scripts: time, frame, playing, camera and counters. */
  snapshot() {
    return {
      time: this.time,
      frame: this.frame(),
      playing: this.playing,
      view: this.viewName,
      follow: this.follow,
      camera: this.camera.position.toArray(),
      target: this.controls.target.toArray(),
      active: (this.activeJoints || []).map((j) => this.data.joints[j]),
      removed: (this.removedJoints || []).map((j) => this.data.joints[j]),
      predicted: Array.from(this._predicted.subarray(0, this._predictedCount), (q, k) => ({
        index: q,
        joint: this.data.joints[this.predictions.joint[q]],
        position: this.predictions.position[q],
        label: this.predictedLabels[k] ? this.predictedLabels[k].textContent : "",
      })),
      showRemoved: this.showRemoved,
      live: this.live,
      liveUpdates: this.liveUpdates || 0,
      // the drawn positions of the points (display frame, m; null: not drawn)
      points: Array.from({ length: this.J }, (_, j) => {
        const a = this.jointBalls.geometry.attributes;
        return a.size.array[j] > 0 ? Array.from(a.position.array.subarray(3 * j, 3 * j + 3)) : null;
      }),
      bells: this.bells.start.length,
      ...this.stats,
    };
  }

  dispose() {
    cancelAnimationFrame(this._raf);
    this._resize.disconnect();
    this.controls.dispose();
    this.renderer.dispose();
    this.root.replaceChildren();
  }
}

export { progressColour };
