// ikaros-py live page: plain JavaScript, no build step, nothing fetched from elsewhere.
// Polls the API (~10 times a second).  The graph is drawn by the server (/api/diagram.svg,
// the same SVG as `ikaros-py graph -o x.svg`); widgets are movable, resizable frames with a
// canvas: plot, image, arena, table, bar, heatmap (grid), raster, polar, text; slider sets a parameter.
// Colours: one per unit (a top-level group or instance), from /api/graph's "colors".
"use strict";

const POLL_MS = 100;
const PALETTE = ["#1f77b4", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#17becf", "#bcbd22", "#7f7f7f",
                 "#2ca02c", "#d62728"];
const DASHES = [[], [7, 4], [2, 3], [10, 3, 2, 3]];
const QUERY = new URLSearchParams(location.search);
const TOKEN = QUERY.get("token");
const $ = (id) => document.getElementById(id);
const SIZES = { plot: [560, 290], arena: [540, 610], image: [560, 480], table: [560, 220], bar: [400, 260],
                heatmap: [360, 300], grid: [360, 300], raster: [560, 260], polar: [320, 360], text: [320, 170],
                slider: [320, 120] };

const S = { graph: null, state: null, widgets: [], lastTick: null, dirty: true, seeking: false, params: {},
            expand: QUERY.get("expand") === "all" ? "all" : new Set((QUERY.get("expand") || "").split(",").filter(Boolean)),
            timers: [], failures: 0, ended: false, marks: "", z: 1 };

async function api(path, body) {
  const headers = {};
  if (TOKEN) headers["X-Ikaros-Token"] = TOKEN;
  const init = { headers, cache: "no-store" };
  if (body !== undefined) {
    init.method = "POST";
    headers["Content-Type"] = "application/json";
    init.body = JSON.stringify(body);
  }
  const resp = await fetch(path, init);
  const type = resp.headers.get("content-type") || "";
  const data = type.startsWith("application/json") ? await resp.json() : await resp.text();
  return { ok: resp.ok, status: resp.status, data, headers: resp.headers };
}

function el(tag, attrs, ...children) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs || {})) {
    if (k === "class") e.className = v;
    else if (k.startsWith("on")) e.addEventListener(k.slice(2), v);
    else e.setAttribute(k, v);
  }
  for (const c of children) e.append(c);
  return e;
}

const flat = (v) => (Array.isArray(v) ? v.flat(Infinity) : [v]);
const size = (info) => info.shape.reduce((a, b) => a * b, 1);
const unitOf = (name) => name.split(".")[0];

function fmt(x) {
  if (x === null || x === undefined) return "NaN";
  if (typeof x === "boolean") return x ? "1" : "0";
  if (typeof x !== "number") return String(x);
  if (Number.isInteger(x)) return String(x);
  const a = Math.abs(x);
  return a !== 0 && (a < 1e-3 || a >= 1e5) ? x.toExponential(3) : x.toFixed(4).replace(/0+$/, "").replace(/\.$/, "");
}

function unitColor(name, fallback) {
  const c = S.graph.colors && S.graph.colors[unitOf(name)];
  return c || fallback || PALETTE[0];
}

function colorOf(spec, i) {
  const c = spec && spec.color;
  if (Array.isArray(c)) return c[i % c.length];
  return c || PALETTE[i % PALETTE.length];
}

function isImage(info) {
  const s = info.shape;
  return info.dtype === "uint8" && (s.length === 2 || (s.length === 3 && [1, 3, 4].includes(s[2]))) &&
    s[0] >= 8 && s[1] >= 8;
}

function niceStep(raw) {           // 1, 2 or 5 times a power of ten
  const p = Math.pow(10, Math.floor(Math.log10(raw)));
  const m = raw / p;
  return (m <= 1 ? 1 : m <= 2 ? 2 : m <= 5 ? 5 : 10) * p;
}

function num(v) { return typeof v === "boolean" ? (v ? 1 : 0) : v; }

// a legend entry: [data-legend=KEY] with a [data-swatch] in the colour (and dash or marker)
function legendEntry(key, label, color, dash, markerKind) {
  const sw = el("i", { "data-swatch": color, class: "swatch" + (markerKind ? " mk-" + markerKind : "") });
  sw.style.setProperty("--c", color);
  if (dash && dash.length) sw.style.borderTopStyle = dash[0] <= 2 ? "dotted" : "dashed";
  return el("span", { "data-legend": key, title: label }, sw, label);
}

// -- widgets --------------------------------------------------------------------------------
class Widget {
  constructor(spec, title) {
    this.spec = spec;
    this.root = el("div", { class: "widget " + spec.type, "data-type": spec.type });
    const close = el("button", { class: "close", title: "close this widget", "data-action": "close",
                                 onclick: () => removeWidget(this) }, "×");
    this.head = el("h3", { title: "drag to move; drag the lower right corner to resize" }, spec.title || title || "");
    this.controls = el("div", { class: "wcontrols" });
    this.body = el("div", { class: "wbody" });
    this.readout = el("div", { class: "readout", "data-readout": "" });
    this.legend = el("div", { class: "legend" });
    this.grip = el("div", { class: "grip", "data-action": "resize", title: "drag to resize" });
    this.root.append(close, this.head, this.controls, this.body, this.legend, this.readout, this.grip);
    const [w, h] = SIZES[spec.type] || [420, 260];
    this.root.style.width = (spec.width || w) + "px";
    this.root.style.height = (spec.height || h) + "px";
    dragToMove(this);
    dragToResize(this);
    this.root.addEventListener("pointerdown", () => { this.root.style.zIndex = String(++S.z); }, true);
  }
  names() { return []; }
  update() {}
  resized() {}
  canvas() {        // a canvas that fills the body and follows the widget's size
    const c = el("canvas", { width: 100, height: 100 });
    this.body.append(c);
    new ResizeObserver(() => {
      const w = Math.max(40, Math.floor(this.body.clientWidth)), h = Math.max(40, Math.floor(this.body.clientHeight));
      if (c.width !== w || c.height !== h) { c.width = w; c.height = h; this.resized(); }
    }).observe(this.body);
    return c;
  }
  rowLabel(n, j, total) {           // a signal's element j: by the view's labels (last axis) if any
    const info = S.graph.outputs[n], shape = info ? info.shape : [];
    const last = shape.length ? shape[shape.length - 1] : 1, labels = this.spec.labels;
    if (total === 1) return n;
    if (labels && labels[j % last] !== undefined)
      return total === last ? `${n} ${labels[j % last]}` : `${n}[${Math.floor(j / last)}] ${labels[j % last]}`;
    return `${n}[${j}]`;
  }
  numberControl(key, label, value, onchange) {
    const input = el("input", { type: "number", step: "any", "data-control": key, title: label,
                                placeholder: "auto" });
    if (value !== undefined && value !== null) input.value = value;
    input.addEventListener("change", () => onchange(input.value === "" ? undefined : Number(input.value)));
    this.controls.append(el("label", {}, label, input));
    return input;
  }
  layout() {        // what Save layout writes: the widget's spec as the graph file takes it, and its place
    const out = cleanSpec(this.spec);
    out.x = Math.round(this.root.offsetLeft); out.y = Math.round(this.root.offsetTop);
    out.width = Math.round(this.root.offsetWidth); out.height = Math.round(this.root.offsetHeight);
    return out;
  }
}

function cleanSpec(spec) {
  const out = {};
  for (const [k, v] of Object.entries(spec)) {
    if (["available", "value", "x", "y", "width", "height"].includes(k) || v === undefined) continue;
    if (k === "layers" || k === "overlays")
      out[k] = v.map((part) => Object.fromEntries(Object.entries(part).filter(([pk]) => !["outputs", "value"].includes(pk))));
    else out[k] = v;
  }
  return out;
}

class PlotWidget extends Widget {
  constructor(spec) {
    super(spec, (spec.signals || []).join(", "));
    this.window = spec.window || 20;
    this.ymin = spec.ymin; this.ymax = spec.ymax;
    this.numberControl("window", "window s", this.window, (v) => {
      if (v > 0) { this.window = v; this.spec.window = v; loadHistory([this]); this.draw(); }
    });
    this.numberControl("ymin", "y min", this.ymin, (v) => { this.ymin = v; this.spec.ymin = v; this.draw(); });
    this.numberControl("ymax", "y max", this.ymax, (v) => { this.ymax = v; this.spec.ymax = v; this.draw(); });
    this.cv = this.canvas();
    this.samples = [];          // [time s, {name: flat values}]
    this.now = 0;
    this.root.dataset.samples = "0";
    this.root.dataset.signals = (spec.signals || []).join(",");
    if (!(spec.signals || []).length) this.body.append(el("div", { class: "note" }, "nothing to plot (not recorded?)"));
    this.cv.addEventListener("mousemove", (e) => this.hover(e));
    this.cv.addEventListener("mouseleave", () => { this.readout.textContent = ""; });
  }
  names() { return this.spec.signals || []; }
  resized() { this.draw(); }
  setHistory(h, now) {                 // the kept (live) or recorded (replay) window up to now
    const rows = h.time.map((t, i) => {
      const row = {};
      for (const n of this.names()) if (h.values[n]) row[n] = h.values[n][i];
      return [t, row];
    });
    if (S.state.mode === "replay") this.samples = rows;
    else {                              // live: the kept samples, then what polling added since
      const last = rows.length ? rows[rows.length - 1][0] : -Infinity;
      this.samples = rows.concat(this.samples.filter((s) => s[0] > last));
    }
    this.root.dataset.samples = String(this.samples.length);
    this.draw(now);
  }
  update(values, time) {
    if (time === null || S.state.mode === "replay") return;
    while (this.samples.length && this.samples[this.samples.length - 1][0] > time) this.samples.pop();  // seek back
    const last = this.samples[this.samples.length - 1];
    const row = {};
    for (const n of this.names()) if (values[n]) row[n] = flat(values[n].value).map(num);
    if (last && last[0] === time) last[1] = row; else this.samples.push([time, row]);
    while (this.samples.length > 1 && this.samples[0][0] < time - Math.max(this.window, 60) * 1.5) this.samples.shift();
    this.root.dataset.samples = String(this.samples.length);
    this.draw(time);
  }
  lines() {             // [signal, flat index, label, colour, dash]
    const out = [], c = this.spec.component, perUnit = {};
    for (const n of this.names()) {
      const info = S.graph.outputs[n], shape = info ? info.shape : [];
      const total = shape.reduce((a, b) => a * b, 1), last = shape.length ? shape[shape.length - 1] : 1;
      const idx = [];
      if (c === undefined) for (let j = 0; j < total; j++) idx.push(j);
      else for (let j = c; j < total; j += last) idx.push(j);
      for (const j of idx.slice(0, 16)) {
        const label = c !== undefined && idx.length === 1 ? `${n}[${c}]` : this.rowLabel(n, j, total);
        const u = unitOf(n), k = perUnit[u] = (perUnit[u] === undefined ? 0 : perUnit[u] + 1);
        const color = S.graph.colors && S.graph.colors[u] ? S.graph.colors[u] : PALETTE[out.length % PALETTE.length];
        out.push([n, j, label, color, DASHES[k % DASHES.length]]);
      }
    }
    return out;
  }
  frame() {
    const W = this.cv.width, H = this.cv.height, L = 52, R = 8, T = 8, B = 22;
    const now = this.now, t0 = now - this.window, lines = this.lines();
    let lo = Infinity, hi = -Infinity;
    for (const [t, row] of this.samples) {
      if (t < t0) continue;
      for (const [n, j] of lines) {
        const v = row[n] && row[n][j];
        if (typeof v === "number" && isFinite(v)) { lo = Math.min(lo, v); hi = Math.max(hi, v); }
      }
    }
    if (!isFinite(lo)) { lo = 0; hi = 1; }
    if (hi - lo < 1e-12) { lo -= 0.5; hi += 0.5; }
    const pad = (hi - lo) * 0.06; lo -= pad; hi += pad;
    if (this.ymin !== undefined) lo = this.ymin;
    if (this.ymax !== undefined) hi = this.ymax;
    if (!(hi > lo)) hi = lo + 1;
    return { W, H, L, R, T, B, t0, now, lo, hi, lines,
             x: (t) => L + (t - t0) / this.window * (W - L - R), y: (v) => T + (hi - v) / (hi - lo) * (H - T - B) };
  }
  draw(now) {
    if (now !== undefined) this.now = now;
    const g = this.cv.getContext("2d"), f = this.frame(), { W, H, L, R, T, B, x, y } = f;
    g.clearRect(0, 0, W, H);
    g.strokeStyle = "#e5e7eb"; g.fillStyle = "#6b7280"; g.font = "10px system-ui"; g.lineWidth = 1;
    const step = niceStep((f.hi - f.lo) / 5);
    for (let v = Math.ceil(f.lo / step) * step; v <= f.hi; v += step) {
      const yy = y(v);
      g.beginPath(); g.moveTo(L, yy); g.lineTo(W - R, yy); g.stroke();
      g.textAlign = "right"; g.fillText(fmt(Number(v.toPrecision(6))), L - 4, yy + 3);
    }
    g.textAlign = "center";
    const tstep = niceStep(this.window / 5);
    for (let t = Math.ceil(f.t0 / tstep) * tstep; t <= f.now; t += tstep) {
      if (t >= 0 && x(t) < W - R - 14) g.fillText(fmt(Number(t.toPrecision(6))) + " s", x(t), H - 6);
    }
    g.strokeStyle = "#9ca3af"; g.setLineDash([]); g.strokeRect(L, T, W - L - R, H - T - B);
    g.save(); g.beginPath(); g.rect(L, T, W - L - R, H - T - B); g.clip();
    for (const [n, j, , color, dash] of f.lines) {
      g.strokeStyle = color; g.lineWidth = 1.6; g.setLineDash(dash); g.beginPath();
      let pen = false;
      for (const [t, row] of this.samples) {
        const v = row[n] && row[n][j];
        if (t < f.t0 || typeof v !== "number" || !isFinite(v)) { pen = false; continue; }
        if (pen) g.lineTo(x(t), y(v)); else { g.moveTo(x(t), y(v)); pen = true; }
      }
      g.stroke();
    }
    g.restore(); g.setLineDash([]);
    const key = f.lines.map(([, , label, c]) => `${label}:${c}`).join("|");
    if (key !== this.legendKey) {
      this.legendKey = key;
      this.legend.replaceChildren(...f.lines.map(([n, , label, color, dash]) => legendEntry(unitOf(n), label, color, dash)));
    }
  }
  hover(e) {              // the value under the cursor: the nearest sample, the nearest line to the pointer
    const f = this.frame(), r = this.cv.getBoundingClientRect();
    const px = (e.clientX - r.left) * this.cv.width / r.width, py = (e.clientY - r.top) * this.cv.height / r.height;
    const t = f.t0 + (px - f.L) / (f.W - f.L - f.R) * this.window;
    let best = null;
    for (const s of this.samples) if (!best || Math.abs(s[0] - t) < Math.abs(best[0] - t)) best = s;
    if (!best) { this.readout.textContent = ""; return; }
    let pick = null;
    for (const [n, j, label] of f.lines) {
      const v = best[1][n] && best[1][n][j];
      if (typeof v !== "number") continue;
      if (!pick || Math.abs(f.y(v) - py) < Math.abs(f.y(pick[1]) - py)) pick = [label, v];
    }
    this.readout.textContent = `t = ${fmt(best[0])} s` + (pick ? `   ${pick[0]} = ${fmt(pick[1])}` : "");
  }
}

class RasterWidget extends PlotWidget {    // events over time: a mark where an element exceeds the threshold
  constructor(spec) {
    super(spec);
    for (const k of ["ymin", "ymax"]) this.controls.querySelector(`[data-control=${k}]`).parentElement.remove();
  }
  draw(now) {
    if (now !== undefined) this.now = now;
    const g = this.cv.getContext("2d"), W = this.cv.width, H = this.cv.height, L = 130, R = 8, T = 6, B = 20;
    const lines = this.lines(), t0 = this.now - this.window, thr = this.spec.threshold ?? 0.5;
    const x = (t) => L + (t - t0) / this.window * (W - L - R), rowH = (H - T - B) / Math.max(1, lines.length);
    g.clearRect(0, 0, W, H);
    g.font = "10px system-ui"; g.fillStyle = "#374151"; g.textAlign = "right";
    lines.forEach(([n, j, label, color], i) => {
      const yy = T + i * rowH;
      const lab = this.spec.labels ? `${unitOf(n)} ${label.slice(n.length).trim()}` : label;
      g.fillStyle = "#374151"; g.fillText(lab.length > 24 ? "…" + lab.slice(-23) : lab, L - 4, yy + rowH / 2 + 3);
      g.fillStyle = color;
      for (const [t, row] of this.samples) {
        const v = row[n] && row[n][j];
        if (t >= t0 && typeof v === "number" && v > thr) g.fillRect(x(t) - 1, yy + 2, 2.5, Math.max(2, rowH - 4));
      }
    });
    g.strokeStyle = "#9ca3af"; g.strokeRect(L, T, W - L - R, H - T - B);
    g.fillStyle = "#6b7280"; g.textAlign = "center";
    const tstep = niceStep(this.window / 5);
    for (let t = Math.ceil(t0 / tstep) * tstep; t <= this.now; t += tstep)
      if (t >= 0) g.fillText(fmt(Number(t.toPrecision(6))) + " s", x(t), H - 5);
    const key = lines.map(([, , l, c]) => l + c).join("|");
    if (key !== this.legendKey) {
      this.legendKey = key;
      this.legend.replaceChildren(...lines.map(([n, , label, color]) => legendEntry(unitOf(n), label, color)));
    }
  }
}

class ImageWidget extends Widget {
  constructor(spec) {
    super(spec, spec.image);
    this.img = el("img", { alt: spec.image });
    this.overlay = el("canvas", { width: 10, height: 10 });
    this.wrap = el("div", { class: "imgwrap" }, this.img, this.overlay);
    this.body.append(this.wrap);
    this.loading = false;
    this.shownTick = null;
    this.img.addEventListener("load", () => {
      this.loading = false;
      this.wrap.style.aspectRatio = `${this.img.naturalWidth} / ${this.img.naturalHeight}`;
      this.drawOverlays();
    });
    this.img.addEventListener("error", () => { this.loading = false; });
    if (!S.graph.outputs[spec.image]) this.body.append(el("div", { class: "note" }, "this image is not in the recording"));
    (spec.overlays || []).forEach((o, i) => {
      const outs = o.outputs || [];
      const units = [...new Set(outs.map(unitOf))];
      if (units.length > 1) units.forEach((u) => this.legend.append(legendEntry(u, `${u}: ${o.label || o.output}`,
        unitColor(u), null, o.marker || "cross")));
      else this.legend.append(legendEntry(units[0] || o.output, `${o.marker || "cross"}: ${o.label || o.output}`,
        colorOf(o, i), null, o.marker || "cross"));
    });
    this.values = {};
  }
  names() { return (this.spec.overlays || []).flatMap((o) => o.outputs || []); }
  update(values, time, tick) {
    this.values = values;
    if (!S.graph.outputs[this.spec.image]) return;
    if (!this.loading && tick !== this.shownTick) {
      this.loading = true; this.shownTick = tick;
      const q = TOKEN ? `&token=${encodeURIComponent(TOKEN)}` : "";
      this.img.src = `/api/image/${encodeURIComponent(this.spec.image)}.jpg?k=${tick}${q}`;
    }
    this.drawOverlays();
  }
  drawOverlays() {
    const w = this.img.naturalWidth, h = this.img.naturalHeight;
    if (!w) return;
    const c = this.overlay;
    if (c.width !== w || c.height !== h) { c.width = w; c.height = h; }
    const g = c.getContext("2d");
    g.clearRect(0, 0, w, h);
    (this.spec.overlays || []).forEach((o, i) => {
      const several = new Set((o.outputs || []).map(unitOf)).size > 1;
      for (const name of o.outputs || []) {
        const v = this.values[name];
        if (!v) continue;
        const pts = v.shape.length === 1 ? [v.value] : v.value;
        const color = several ? unitColor(name) : colorOf(o, i);
        for (const p of pts) marker(g, p[0], p[1], o.marker || "cross", color, (o.size || 10) * w / 640);
      }
    });
  }
}

function marker(g, x, y, kind, color, r) {
  if (typeof x !== "number" || typeof y !== "number") return;
  g.strokeStyle = color; g.fillStyle = color; g.lineWidth = Math.max(1.5, r / 5);
  g.beginPath();
  if (kind === "circle") { g.arc(x, y, r * 1.6, 0, 2 * Math.PI); g.stroke(); }
  else if (kind === "dot") { g.arc(x, y, r * 0.45, 0, 2 * Math.PI); g.fill(); }
  else { g.moveTo(x - r, y - r); g.lineTo(x + r, y + r); g.moveTo(x + r, y - r); g.lineTo(x - r, y + r); g.stroke(); }
}

class ArenaWidget extends Widget {
  constructor(spec) {
    super(spec, "arena");
    this.bounds = spec.bounds || [-1, -1, 1, 1];
    this.cv = this.canvas();
    this.values = {};
    this.buildLegend();
  }
  resized() { this.draw(); }
  // a layer whose outputs belong to several units is drawn in each unit's colour; a body row
  // labelled with a unit's name takes that unit's colour: the same as in the plots and the diagram
  perUnit(layer) { return new Set((layer.outputs || []).map(unitOf)).size > 1; }
  rowColor(layer, i) {
    const lab = layer.labels && layer.labels[i];
    if (lab && S.graph.colors && S.graph.colors[lab]) return S.graph.colors[lab];
    return colorOf(layer, i);
  }
  buildLegend() {
    const seen = new Set(), add = (key, label, color, mk) => {
      if (seen.has(key)) return; seen.add(key); this.legend.append(legendEntry(key, label, color, null, mk));
    };
    for (const [i, layer] of (this.spec.layers || []).entries()) {
      if (layer.kind === "bodies" && layer.labels) layer.labels.forEach((lab, j) => add(lab, lab, this.rowColor(layer, j)));
      if (this.perUnit(layer)) for (const u of new Set(layer.outputs.map(unitOf))) add(u, u, unitColor(u));
    }
    for (const [i, layer] of (this.spec.layers || []).entries()) {
      if (layer.label) {
        const mk = layer.kind === "points" ? layer.marker || "cross" : layer.kind === "polygons" ? "area" : null;
        const color = this.perUnit(layer) ? "#6b7280" : colorOf(layer, i);
        add(layer.label, layer.label, color, mk);
      }
    }
  }
  names() { return (this.spec.layers || []).flatMap((l) => l.outputs || []); }
  update(values) { this.values = values; this.draw(); }
  data(layer) {
    if ("value" in layer) return layer.value === null ? [] : [[null, layer.value]];
    return (layer.outputs || []).map((n) => [n, this.values[n] && this.values[n].value]).filter((v) => v[1] !== undefined);
  }
  draw() {
    const c = this.cv, g = c.getContext("2d"), [x0, y0, x1, y1] = this.bounds;
    const s = Math.min(c.width / (x1 - x0), c.height / (y1 - y0)), sx = s, sy = s;     // keep the aspect
    const ox = (c.width - (x1 - x0) * s) / 2, oy = (c.height - (y1 - y0) * s) / 2;
    const X = (x) => ox + (x - x0) * sx, Y = (y) => oy + (y1 - y) * sy;     // world y up, canvas y down
    g.clearRect(0, 0, c.width, c.height);
    g.fillStyle = "#fbfbf8"; g.fillRect(ox, oy, (x1 - x0) * s, (y1 - y0) * s);
    g.strokeStyle = "#9ca3af"; g.lineWidth = 1; g.strokeRect(ox + 0.5, oy + 0.5, (x1 - x0) * s - 1, (y1 - y0) * s - 1);
    const ok = (p) => Array.isArray(p) && typeof p[0] === "number" && typeof p[1] === "number";
    for (const layer of this.spec.layers || []) {
      const sets = this.data(layer), several = this.perUnit(layer);
      sets.forEach(([name, value], k) => {
        const perOutput = layer.outputs && layer.outputs.length > 1;
        const color = (i) => (several && name ? unitColor(name) : layer.kind === "bodies" ? this.rowColor(layer, i)
                                                                 : colorOf(layer, perOutput ? k : i));
        if (layer.kind === "rects") {
          (Array.isArray(value[0]) ? value : [value]).forEach((r, i) => {
            g.fillStyle = color(i); g.fillRect(X(r[0]), Y(r[3]), (r[2] - r[0]) * sx, (r[3] - r[1]) * sy);
          });
        } else if (layer.kind === "polylines") {
          const lines = ok(value[0]) ? [value] : value;
          lines.forEach((pts, i) => {
            if (!pts || pts.length < 2) return;
            g.strokeStyle = color(i); g.lineWidth = 1.5; g.setLineDash([5, 4]); g.beginPath();
            pts.forEach((p, j) => (j ? g.lineTo(X(p[0]), Y(p[1])) : g.moveTo(X(p[0]), Y(p[1]))));
            if (layer.closed) g.closePath();
            g.stroke(); g.setLineDash([]);
          });
        } else if (layer.kind === "polygons") {
          if (!value.every(ok)) return;
          g.fillStyle = color(k); g.strokeStyle = color(k); g.globalAlpha = 0.14; g.beginPath();
          value.forEach((p, j) => (j ? g.lineTo(X(p[0]), Y(p[1])) : g.moveTo(X(p[0]), Y(p[1]))));
          g.closePath(); g.fill(); g.globalAlpha = 0.7; g.lineWidth = 1; g.stroke(); g.globalAlpha = 1;
        } else if (layer.kind === "bodies") {
          const rows = ok(value) ? [value] : value, rad = Math.max(3, (layer.radius || 0.03) * sx);
          rows.forEach((p, i) => {
            if (!ok(p)) return;
            g.fillStyle = color(i); g.strokeStyle = "#111"; g.lineWidth = 1;
            g.beginPath(); g.arc(X(p[0]), Y(p[1]), rad, 0, 2 * Math.PI); g.fill(); g.stroke();
            if (typeof p[2] === "number") {
              g.beginPath(); g.moveTo(X(p[0]), Y(p[1]));
              g.lineTo(X(p[0] + Math.cos(p[2]) * rad * 1.8 / sx), Y(p[1] + Math.sin(p[2]) * rad * 1.8 / sy));
              g.strokeStyle = "#fff"; g.lineWidth = 2; g.stroke();
            }
            if (layer.labels && layer.labels[i]) {
              g.fillStyle = "#111"; g.font = "11px system-ui"; g.textAlign = "left";
              g.fillText(layer.labels[i], X(p[0]) + rad + 3, Y(p[1]) - rad);
            }
          });
        } else if (layer.kind === "points") {
          const rows = ok(value) ? [value] : value;
          rows.forEach((p, i) => { if (ok(p)) marker(g, X(p[0]), Y(p[1]), layer.marker || "cross", color(i), 6); });
        }
      });
    }
  }
}

class TableWidget extends Widget {
  constructor(spec) {
    super(spec, (spec.signals || []).join(", "));
    this.table = el("table", { class: "values" });
    this.body.append(this.table);
    this.body.classList.add("scroll");
    this.cells = {};
    for (const n of spec.signals || []) {
      const v = el("td", { class: "v" }, "");
      this.cells[n] = v;
      const info = S.graph.outputs[n];
      const name = el("td", {}, n); name.style.color = unitColor(n, "#1d2330");
      this.table.append(el("tr", {}, name, el("td", {}, info ? `(${info.shape.join(", ")})` : ""), v));
    }
  }
  names() { return this.spec.signals || []; }
  update(values) {
    for (const [n, cell] of Object.entries(this.cells)) {
      const v = values[n];
      if (!v) continue;
      const items = flat(v.value);
      cell.textContent = items.slice(0, 48).map(fmt).join("  ") + (items.length > 48 ? `  … (${items.length})` : "");
    }
  }
}

class TextWidget extends TableWidget {
  constructor(spec) {
    super(spec);
    this.root.classList.add("text");
  }
}

class SliderWidget extends Widget {   // Ikaros's slider: sets one run-time parameter between ticks
  constructor(spec) {
    super(spec, spec.parameter);
    const lo = spec.min ?? 0, hi = spec.max ?? 1;
    this.range = el("input", { type: "range", "data-slider": spec.parameter, min: lo, max: hi, step: spec.step ?? 0.01 });
    this.number = el("input", { type: "text", class: "num", "data-slider-number": spec.parameter });
    this.range.addEventListener("input", () => { this.number.value = this.range.value; });
    for (const f of [this.range, this.number]) {
      if (S.state && S.state.mode === "replay") f.disabled = true;
      f.addEventListener("change", () => this.send(f.value));
    }
    this.body.append(el("div", { class: "fields" }, this.range, this.number));
    this.show(spec.value);
  }
  show(value) {
    if (value === null || value === undefined || typeof value === "object") return;
    for (const f of [this.range, this.number]) if (document.activeElement !== f) f.value = String(value);
  }
  async send(value) {
    const name = this.spec.parameter;
    const r = await api("/api/params", { [name]: value });
    if (r.ok) {
      const v = r.data.applied[name];
      this.readout.textContent = "";
      if (S.params[name]) S.params[name].value = v;
      this.show(v);
    } else {
      this.readout.textContent = r.data.error;      // e.g. a parameter that is not a run-time one
      this.show(S.params[name] ? S.params[name].value : this.spec.value);
    }
  }
  update() { const p = S.params[this.spec.parameter]; if (p) this.show(p.value); }
}

class BarWidget extends Widget {
  constructor(spec) {
    super(spec, (spec.signals || []).join(", "));
    this.cv = this.canvas();
    this.values = {};
    this.cv.addEventListener("mousemove", (e) => this.hover(e));
  }
  names() { return this.spec.signals || []; }
  resized() { this.draw(); }
  update(values) { this.values = values; this.draw(); }
  bars() {
    const out = [];
    for (const n of this.names()) {
      const v = this.values[n], info = S.graph.outputs[n];
      const items = v ? flat(v.value).map(num) : new Array(info ? size(info) : 0).fill(null);
      items.slice(0, 64).forEach((x, j) => out.push([this.rowLabel(n, j, items.length), x, unitColor(n), n]));
    }
    return out;
  }
  draw() {
    const g = this.cv.getContext("2d"), W = this.cv.width, H = this.cv.height, L = 44, R = 6, T = 8, B = 36;
    const bars = this.bars();
    const vals = bars.map((b) => b[1]).filter((v) => typeof v === "number" && isFinite(v));
    let lo = this.spec.ymin ?? Math.min(0, ...vals), hi = this.spec.ymax ?? Math.max(1e-9, ...vals);
    if (!(hi > lo)) hi = lo + 1;
    const y = (v) => T + (hi - v) / (hi - lo) * (H - T - B);
    g.clearRect(0, 0, W, H);
    g.font = "10px system-ui"; g.fillStyle = "#6b7280"; g.strokeStyle = "#e5e7eb"; g.textAlign = "right";
    const step = niceStep((hi - lo) / 4);
    for (let v = Math.ceil(lo / step) * step; v <= hi; v += step) {
      g.beginPath(); g.moveTo(L, y(v)); g.lineTo(W - R, y(v)); g.stroke(); g.fillText(fmt(Number(v.toPrecision(6))), L - 4, y(v) + 3);
    }
    const bw = (W - L - R) / Math.max(1, bars.length);
    this.geometry = { L, bw };
    bars.forEach(([label, v, color], i) => {
      if (typeof v === "number" && isFinite(v)) {
        const top = y(Math.max(v, lo)), base = y(Math.max(lo, Math.min(0, hi)));
        g.fillStyle = color; g.fillRect(L + i * bw + bw * 0.12, Math.min(top, base), bw * 0.76, Math.abs(base - top));
      }
      g.save(); g.fillStyle = "#374151"; g.translate(L + (i + 0.5) * bw, H - B + 10); g.textAlign = "center";
      const short = label.split(" ").slice(-2).join(" ");
      g.fillText(short.length > 14 ? "…" + short.slice(-13) : short, 0, 0); g.restore();
    });
    const key = [...new Set(bars.map((b) => b[3]))].join("|");
    if (key !== this.legendKey) {
      this.legendKey = key;
      this.legend.replaceChildren(...[...new Set(bars.map((b) => b[3]))].map((n) => legendEntry(unitOf(n), n, unitColor(n))));
    }
  }
  hover(e) {
    if (!this.geometry) return;
    const r = this.cv.getBoundingClientRect(), px = (e.clientX - r.left) * this.cv.width / r.width;
    const bars = this.bars(), i = Math.floor((px - this.geometry.L) / this.geometry.bw);
    this.readout.textContent = bars[i] ? `${bars[i][0]} = ${fmt(bars[i][1])}` : "";
  }
}

const STOPS = [[68, 1, 84], [59, 82, 139], [33, 145, 140], [94, 201, 98], [253, 231, 37]];   // viridis
function viridis(f) {
  f = Math.max(0, Math.min(1, f)) * (STOPS.length - 1);
  const i = Math.min(STOPS.length - 2, Math.floor(f)), u = f - i;
  return `rgb(${STOPS[i].map((c, k) => Math.round(c + (STOPS[i + 1][k] - c) * u)).join(",")})`;
}

class HeatmapWidget extends Widget {
  constructor(spec) {
    super(spec, spec.signal);
    this.cv = this.canvas();
    this.value = null;
    this.cv.addEventListener("mousemove", (e) => this.hover(e));
    if (!S.graph.outputs[spec.signal]) this.body.append(el("div", { class: "note" }, "not in the recording"));
  }
  names() { return [this.spec.signal]; }
  resized() { this.draw(); }
  update(values) { if (values[this.spec.signal]) { this.value = values[this.spec.signal]; this.draw(); } }
  grid() {
    if (!this.value) return null;
    const v = this.value.value, rows = Array.isArray(v) ? (Array.isArray(v[0]) ? v.map((r) => flat(r).map(num)) : [v.map(num)]) : [[num(v)]];
    return rows;
  }
  draw() {
    const g = this.cv.getContext("2d"), W = this.cv.width, H = this.cv.height, rows = this.grid();
    g.clearRect(0, 0, W, H);
    if (!rows) return;
    const all = rows.flat().filter((x) => typeof x === "number" && isFinite(x));
    const lo = this.spec.vmin ?? Math.min(...all), hi0 = this.spec.vmax ?? Math.max(...all), hi = hi0 > lo ? hi0 : lo + 1;
    const nr = rows.length, nc = Math.max(...rows.map((r) => r.length)), cw = W / nc, ch = (H - 14) / nr;
    this.geometry = { cw, ch, rows };
    rows.forEach((r, i) => r.forEach((x, j) => {
      g.fillStyle = typeof x === "number" && isFinite(x) ? viridis((x - lo) / (hi - lo)) : "#ddd";
      g.fillRect(j * cw, i * ch, Math.ceil(cw), Math.ceil(ch));
    }));
    g.fillStyle = "#374151"; g.font = "10px system-ui"; g.textAlign = "left";
    g.fillText(`${fmt(lo)} … ${fmt(hi)}  (${nr} × ${nc})`, 2, H - 3);
  }
  hover(e) {
    if (!this.geometry) return;
    const r = this.cv.getBoundingClientRect();
    const i = Math.floor((e.clientY - r.top) * this.cv.height / r.height / this.geometry.ch);
    const j = Math.floor((e.clientX - r.left) * this.cv.width / r.width / this.geometry.cw);
    const row = this.geometry.rows[i];
    this.readout.textContent = row && row[j] !== undefined ? `[${i}, ${j}] = ${fmt(row[j])}` : "";
  }
}

class PolarWidget extends Widget {       // angles (rad, 0 = +x, counter-clockwise) as rays on a circle
  constructor(spec) {
    super(spec, (spec.signals || []).join(", "));
    this.cv = this.canvas();
    this.values = {};
  }
  names() { return this.spec.signals || []; }
  resized() { this.draw(); }
  update(values) { this.values = values; this.draw(); }
  draw() {
    const g = this.cv.getContext("2d"), W = this.cv.width, H = this.cv.height;
    const cx = W / 2, cy = H / 2, r = Math.min(W, H) / 2 - 16;
    g.clearRect(0, 0, W, H);
    g.strokeStyle = "#d1d5db"; g.lineWidth = 1;
    g.beginPath(); g.arc(cx, cy, r, 0, 2 * Math.PI); g.stroke();
    g.beginPath(); g.moveTo(cx - r, cy); g.lineTo(cx + r, cy); g.moveTo(cx, cy - r); g.lineTo(cx, cy + r); g.stroke();
    g.fillStyle = "#6b7280"; g.font = "10px system-ui"; g.textAlign = "center";
    g.fillText("0", cx + r + 8, cy + 3); g.fillText("π/2", cx, cy - r - 4);
    const entries = [];
    const perUnit = {};
    for (const n of this.names()) {
      const v = this.values[n];
      if (!v) continue;
      const items = flat(v.value);
      items.slice(0, 32).forEach((a, j) => {
        const u = unitOf(n), k = perUnit[u] = (perUnit[u] === undefined ? 0 : perUnit[u] + 1);
        entries.push([this.rowLabel(n, j, items.length), a, unitColor(n), DASHES[k % DASHES.length], n]);
      });
    }
    for (const [, a, color, dash] of entries) {
      if (typeof a !== "number" || !isFinite(a)) continue;
      g.strokeStyle = color; g.lineWidth = 2.5; g.setLineDash(dash);
      g.beginPath(); g.moveTo(cx, cy); g.lineTo(cx + Math.cos(a) * r, cy - Math.sin(a) * r); g.stroke();
    }
    g.setLineDash([]);
    const key = entries.map((e) => e[0]).join("|");
    if (key !== this.legendKey) {
      this.legendKey = key;
      this.legend.replaceChildren(...entries.map(([label, , color, dash, n]) => legendEntry(unitOf(n), label, color, dash)));
    }
    this.readout.textContent = entries.map(([label, a]) => `${label.split(".")[0]} ${fmt(a)}`).join("  ");
  }
}

const KINDS = { plot: PlotWidget, image: ImageWidget, arena: ArenaWidget, table: TableWidget, bar: BarWidget,
                heatmap: HeatmapWidget, grid: HeatmapWidget, raster: RasterWidget, polar: PolarWidget, text: TextWidget,
                slider: SliderWidget };

function place(w) {             // the spec's place, or the first free spot in reading order
  const box = $("widgets"), W = Math.max(box.clientWidth, 700), gap = 12;
  const r = w.root;
  if (w.spec.x !== undefined && w.spec.y !== undefined) { r.style.left = w.spec.x + "px"; r.style.top = w.spec.y + "px"; return; }
  const others = S.widgets.filter((o) => o !== w).map((o) => [o.root.offsetLeft, o.root.offsetTop, o.root.offsetWidth, o.root.offsetHeight]);
  const ww = r.offsetWidth, hh = r.offsetHeight;
  const free = (x, y) => others.every(([ox, oy, ow, oh]) => x + ww + gap <= ox || ox + ow + gap <= x || y + hh + gap <= oy || oy + oh + gap <= y);
  const ys = [0, ...others.map((o) => o[1] + o[3] + gap)].sort((a, b) => a - b);
  const xs = [0, ...others.map((o) => o[0] + o[2] + gap)].sort((a, b) => a - b);
  for (const y of ys) for (const x of xs) if (x + ww <= W && free(x, y)) { r.style.left = x + "px"; r.style.top = y + "px"; return; }
  r.style.left = "0px"; r.style.top = (Math.max(0, ...others.map((o) => o[1] + o[3])) + gap) + "px";
}

function fitContainer() {
  const box = $("widgets");
  box.style.height = Math.max(200, ...S.widgets.map((w) => w.root.offsetTop + w.root.offsetHeight + 12)) + "px";
}

function dragToMove(w) {
  w.head.addEventListener("pointerdown", (e) => {
    e.preventDefault();
    const r = w.root, x0 = e.clientX, y0 = e.clientY, l0 = r.offsetLeft, t0 = r.offsetTop;
    r.classList.add("dragging");
    const move = (ev) => {
      r.style.left = Math.max(0, l0 + ev.clientX - x0) + "px";
      r.style.top = Math.max(0, t0 + ev.clientY - y0) + "px";
    };
    const up = () => {
      r.classList.remove("dragging"); fitContainer();
      window.removeEventListener("pointermove", move); window.removeEventListener("pointerup", up);
    };
    window.addEventListener("pointermove", move);
    window.addEventListener("pointerup", up);
  });
}

function dragToResize(w) {
  w.grip.addEventListener("pointerdown", (e) => {
    e.preventDefault(); e.stopPropagation();
    const r = w.root, x0 = e.clientX, y0 = e.clientY, w0 = r.offsetWidth, h0 = r.offsetHeight;
    const move = (ev) => {
      r.style.width = Math.max(160, w0 + ev.clientX - x0) + "px";
      r.style.height = Math.max(120, h0 + ev.clientY - y0) + "px";
    };
    const up = () => {
      fitContainer();
      window.removeEventListener("pointermove", move); window.removeEventListener("pointerup", up);
    };
    window.addEventListener("pointermove", move);
    window.addEventListener("pointerup", up);
  });
}

function addWidget(spec) {
  const w = new KINDS[spec.type](spec);
  $("widgets").append(w.root);
  place(w);
  S.widgets.push(w);
  new ResizeObserver(fitContainer).observe(w.root);
  fitContainer();
  S.dirty = true;
  return w;
}

function removeWidget(w) {
  S.widgets = S.widgets.filter((x) => x !== w);
  w.root.remove();
  fitContainer();
}

function showOutput(name) {
  const info = S.graph.outputs[name];
  if (!info) return;
  let w;
  if (isImage(info)) w = addWidget({ type: "image", image: name, overlays: [] });
  else if (size(info) <= 16) w = addWidget({ type: "plot", signals: [name] });
  else if (info.shape.length === 2) w = addWidget({ type: "heatmap", signal: name });
  else w = addWidget({ type: "table", signals: [name] });
  loadHistory([w]);
  w.root.scrollIntoView({ block: "nearest" });
  poll();
}

// the kept (live) or recorded (replay) past of plots and rasters, so they open full
async function loadHistory(widgets) {
  const plots = widgets.filter((w) => w instanceof PlotWidget && w.names().length);
  if (!plots.length || !S.state) return;
  const names = [...new Set(plots.flatMap((w) => w.names()))].filter((n) => S.graph.outputs[n]);
  if (!names.length) return;
  const span = Math.max(...plots.map((w) => w.window));
  const h = await api(`/api/history?seconds=${span}&names=` + names.map(encodeURIComponent).join(","));
  if (!h.ok) return;
  const now = h.data.time.length ? h.data.time[h.data.time.length - 1] : 0;
  for (const w of plots) w.setHistory(h.data, Math.max(now, w.now || 0));
}

// -- save layout: a views: block the graph file takes as it is -----------------------------
function yamlOf(v) {           // JSON is YAML's flow style: one widget a line
  return JSON.stringify(v);
}

function layoutYaml() {
  return "views:\n" + S.widgets.map((w) => "  - " + yamlOf(w.layout())).join("\n") + "\n";
}

function saveLayout() {
  const text = layoutYaml();
  const a = el("a", { href: URL.createObjectURL(new Blob([text], { type: "text/yaml" })), download: "views.yaml" });
  document.body.append(a); a.click(); a.remove();
}

// -- the diagram ----------------------------------------------------------------------------
async function loadDiagram() {
  const expand = S.expand === "all" ? "all" : [...S.expand].join(",");
  const r = await api("/api/diagram.svg?expand=" + encodeURIComponent(expand));
  const box = $("tree");
  if (!r.ok) {                       // a recording whose graph file is gone: its modules as a list
    box.replaceChildren(el("p", { class: "hint" }, (r.data && r.data.error) || "no diagram"),
      ...S.graph.modules.map((m) => el("div", { class: "module", "data-module": m.name, onclick: () => showNode(m.name) },
        el("b", {}, m.name), " ", el("span", { class: "cls" }, m.class))));
    return;
  }
  box.innerHTML = r.data;            // the server's own drawing; every name in it is escaped there
  const svg = box.querySelector("svg");
  svg.addEventListener("click", (e) => {
    const group = e.target.closest("[data-group]"), node = e.target.closest("[data-module]");
    if (node) return showNode(node.dataset.module);
    if (group && (group.dataset.collapsed === "true" || e.target.classList.contains("head"))) toggleGroup(group.dataset.group);
  });
  if (S.selected) { const n = svg.querySelector(`[data-module="${CSS.escape(S.selected)}"]`); if (n) n.classList.add("selected"); }
}

function toggleGroup(name) {
  const all = S.graph.groups.map((g) => g.name);
  let open = S.expand === "all" ? new Set(all) : new Set(S.expand);
  if (open.has(name)) { for (const g of [...open]) if (g === name || g.startsWith(name + ".")) open.delete(g); }
  else { open.add(name); let p = name; while (p.includes(".")) { p = p.slice(0, p.lastIndexOf(".")); open.add(p); } }
  S.expand = all.every((g) => open.has(g)) ? "all" : open;
  loadDiagram();
}

function showNode(name) {
  const m = S.graph.modules.find((x) => x.name === name);
  if (!m) return;
  S.selected = name;
  for (const n of $("tree").querySelectorAll(".selected")) n.classList.remove("selected");
  const node = $("tree").querySelector(`[data-module="${CSS.escape(name)}"]`);
  if (node) node.classList.add("selected");
  const outs = el("div", { class: "outputs" });
  for (const o of m.outputs) {
    const info = S.graph.outputs[o];
    outs.append(el("span", { class: "output", "data-output": o, title: `${o} (${info.shape.join(" × ") || "scalar"}, ${info.dtype}): click to show`,
                             onclick: () => showOutput(o) }, o.slice(m.name.length + 1)));
  }
  const params = el("table", { class: "values" });
  for (const [p, v] of Object.entries(m.params || {})) {
    const live = S.params[`${name}.${p}`] ? " (live)" : "";
    params.append(el("tr", {}, el("td", {}, p + live), el("td", { class: "v" }, JSON.stringify(v))));
  }
  const sw = el("i", { class: "swatch" }); sw.style.setProperty("--c", unitColor(name));
  $("node-info").replaceChildren(
    el("div", { class: "node-title", "data-node": name }, sw, el("b", {}, name), " ", el("span", { class: "cls" }, m.class)),
    el("h4", {}, "outputs (click to show)"), outs,
    el("h4", {}, "inputs"), el("div", { class: "cls" }, m.inputs.join(", ") || "none"),
    el("h4", {}, "parameters"), params);
}

// -- parameters -----------------------------------------------------------------------------
function isNumberType(p) { return /^(float|int|number)/.test(p.type || "") && typeof p.value === "number"; }

async function loadParams() {
  const r = await api("/api/params");
  if (!r.ok) return;
  S.params = r.data;
  const box = $("params");
  const names = Object.keys(r.data);
  if (!names.length) { box.replaceChildren(el("p", { class: "hint" }, "no run-time parameters")); return; }
  const readonly = S.state && S.state.mode === "replay";
  for (const name of names) {
    const p = r.data[name];
    let row = box.querySelector(`.param[data-name="${CSS.escape(name)}"]`);
    if (!row) {
      const fields = [];
      if (p.choices) {
        const f = el("select", { "data-param": name });
        for (const c of p.choices) f.append(el("option", { value: c }, c));
        fields.push(f);
      } else if (isNumberType(p) && p.min !== null && p.max !== null && p.min !== undefined && p.max !== undefined) {
        const int = /^int/.test(p.type);
        const range = el("input", { type: "range", "data-param": name, min: p.min, max: p.max,
                                    step: int ? 1 : (p.max - p.min) / 200 });
        const box2 = el("input", { type: "text", class: "num", "data-param-number": name });
        range.addEventListener("input", () => { box2.value = range.value; });
        fields.push(range, box2);
      } else fields.push(el("input", { "data-param": name, type: "text" }));
      for (const f of fields) {
        if (readonly) f.disabled = true;
        f.addEventListener("change", () => setParam(name, f));
      }
      row = el("div", { class: "param", "data-name": name, title: `${p.type}: ${p.doc || ""}` },
               el("label", {}, name), el("div", { class: "fields" }, ...fields));
      box.append(row);
    }
    showParam(row, p.value);
  }
}

function showParam(row, value) {
  for (const f of row.querySelectorAll("input, select")) {
    if (document.activeElement === f) continue;
    f.value = value === null ? "" : String(value);
  }
}

async function setParam(name, field) {
  const err = $("param-error");
  const sent = field.value;
  const r = await api("/api/params", { [name]: sent });
  const row = field.closest(".param");
  if (r.ok) {
    // a refusal stays until its own parameter is set: the answer to an earlier edit of another one
    // (a select's, arriving late) must not hide it
    if (!err.dataset.param || err.dataset.param === name) err.classList.add("hidden");
    field.classList.add("changed");
    setTimeout(() => field.classList.remove("changed"), 1200);
    field.dataset.applied = String(r.data.applied[name]);
    S.params[name] = Object.assign(S.params[name] || {}, { value: r.data.applied[name] });
    if (field.value === sent) showParam(row, r.data.applied[name]);   // unless typed over meanwhile
    for (const f of row.querySelectorAll("input, select")) f.dataset.applied = String(r.data.applied[name]);
  } else {
    err.textContent = r.data.error;
    err.dataset.param = name;
    err.classList.remove("hidden");
    field.blur();
    const running = S.params[name] ? S.params[name].value : null;    // back to the running value
    showParam(row, running);
    row.dataset.refused = sent;
  }
}

// -- controls and the poll loop -------------------------------------------------------------
async function control(body) {
  const r = await api("/api/control", body);
  if (!r.ok) message(r.data.error); else showState(r.data);
  S.dirty = true;
  poll();
}

function message(text) {
  const m = $("message");
  m.textContent = text || "";
  m.classList.toggle("hidden", !text);
}

function showMarks(st) {       // replay: where a parameter was edited, on the timeline
  const changes = st.param_changes || [];
  const key = `${st.first_tick}:${st.ticks}:${changes.map((c) => c.tick).join(",")}`;
  if (key === S.marks) return;
  S.marks = key;
  const span = Math.max(1, st.ticks - 1);
  $("timeline-marks").replaceChildren(...changes.map((c) => {
    const what = Object.entries(c.values).map(([k, v]) => `${k} = ${JSON.stringify(v)}`).join(", ");
    const b = el("button", { class: "mark", "data-param-change-tick": c.tick, title: `tick ${c.tick}: ${what}`,
                             onclick: () => control({ action: "seek", tick: c.tick }) }, "◆");
    b.style.left = `calc(${((c.tick - st.first_tick) / span) * 100}% - 6px)`;
    return b;
  }));
}

function showState(st) {
  // After the end only a later final state may change the page: a poll or the Stop answer sent
  // before the loop's last tick and answered after another reply must not put an older tick back.
  if (S.ended && (st.state !== "stopped" || st.tick < S.state.tick)) return;
  S.state = st;
  $("state").textContent = st.state;
  $("state").className = "badge state " + st.state;
  $("tick").textContent = st.tick;
  $("clock").textContent = (st.time || 0).toFixed(2) + " s";
  $("rate").textContent = (st.ticks_per_s || 0).toFixed(st.ticks_per_s >= 100 ? 0 : 1) + " ticks/s";
  const ended = st.state === "stopped";
  for (const id of ["play", "pause", "step", "stop"]) $(id).disabled = ended;
  if (st.mode === "live") {
    $("realtime").checked = !!st.realtime;
    $("realtime").disabled = ended;
    if (ended) {
      message(`The run has ended at tick ${st.tick}` + (st.reason ? ` (${st.reason})` : "") +
              `; the recording is complete up to tick ${st.tick}. The page no longer polls.`);
      document.body.dataset.ended = "true";
    }
  } else {
    const tl = $("timeline");
    tl.min = st.first_tick; tl.max = st.first_tick + Math.max(0, st.ticks - 1);
    if (!S.seeking) tl.value = st.tick;
    $("timeline-label").textContent = `tick ${st.tick} / ${st.first_tick + st.ticks - 1}` +
      (st.status && st.status !== "complete" ? ` (${st.status})` : "");
    showMarks(st);
    if (ended) { message("The viewer has stopped; the page no longer polls."); document.body.dataset.ended = "true"; }
  }
  if (ended && !S.ended) { S.ended = true; S.dirty = true; stopPolling(); }
}

function stopPolling() {
  for (const t of S.timers) clearInterval(t);
  S.timers = [];
}

let polling = false;
async function poll(final) {
  if (polling || (S.ended && !final)) return;
  polling = true;
  try {
    const st = await api("/api/state");
    showState(st.data);
    if (st.data.tick !== S.lastTick || S.dirty) {
      S.dirty = false;
      S.lastTick = st.data.tick;
      const names = [...new Set(S.widgets.flatMap((w) => w.names()))].filter((n) => S.graph.outputs[n]);
      let values = {}, time = null, tick = st.data.tick;
      if (names.length) {
        const r = await api("/api/outputs?names=" + names.map(encodeURIComponent).join(","));
        if (r.ok) {
          values = r.data;
          time = Number(r.headers.get("X-Ikaros-Time"));
          tick = Number(r.headers.get("X-Ikaros-Tick"));
        } else if (r.status === 503 || r.status === 409) {
          S.dirty = true;       // not copied yet (a slow tick) or being re-read: ask again next poll
        }
      }
      for (const w of S.widgets) w.update(values, time, tick);
      if (st.data.mode === "replay" && time !== null) await loadHistory(S.widgets);
    }
    S.failures = 0;
    if (S.ended && !final) { polling = false; return poll(true); }   // the final values, once
  } catch (e) {
    if (S.ended) return;              // the server closed after the run ended: nothing more to ask
    S.failures += 1;
    message("lost the connection to the server" + (S.failures >= 3 ? "; the page no longer polls" : ""));
    if (S.failures >= 3) { S.ended = true; stopPolling(); }
  } finally {
    polling = false;
  }
}

async function start() {
  const g = await api("/api/graph");
  const st = await api("/api/state");
  S.graph = g.data;
  document.body.classList.add(st.data.mode);
  $("mode").textContent = st.data.mode === "live" ? "live" : "replay";
  $("title").textContent = g.data.path || "";
  document.title = `ikaros-py ${st.data.mode}: ${g.data.path || ""}`;
  showState(st.data);
  // the controls work from now on: a page that shows the graph must not ignore a click or a seek
  $("play").onclick = () => control(Object.assign({ action: "play" },
    S.state.mode === "replay" ? { speed: Number($("speed").value) } : {}));
  $("pause").onclick = () => control({ action: "pause" });
  $("step").onclick = () => control({ action: "step" });
  $("stop").onclick = () => control({ action: "stop" });
  $("realtime").onchange = () => control({ action: "realtime", on: $("realtime").checked });
  $("speed").onchange = () => control({ action: "speed", speed: Number($("speed").value) });
  $("save-layout").onclick = saveLayout;
  $("variant").onchange = async () => {
    await control({ action: "open", variant: $("variant").value });
    location.reload();
  };
  const tl = $("timeline");
  tl.addEventListener("input", () => { S.seeking = true; control({ action: "seek", tick: Number(tl.value) }); });
  tl.addEventListener("change", () => { S.seeking = false; });
  if (st.data.mode === "replay") $("param-note").textContent = "(values at the cursor)";
  await loadDiagram();
  if (st.data.mode === "replay" && st.data.variants && st.data.variants.length) {
    $("variant-box").classList.remove("hidden");
    $("variant").replaceChildren(...st.data.variants.map((v) => el("option", { value: v }, v)));
    $("variant").value = st.data.variant;
  }
  for (const v of g.data.views || []) if (KINDS[v.type]) addWidget(v);
  await loadParams();
  await loadHistory(S.widgets);
  if (!S.ended) S.timers.push(setInterval(poll, POLL_MS), setInterval(loadParams, 2000));
  poll(S.ended);
  document.body.dataset.ready = "true";      // everything is wired (tests and scripts wait for this)
}

start();
