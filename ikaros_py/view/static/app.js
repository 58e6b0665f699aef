// ikaros-py live page: plain JavaScript, no build step, nothing fetched from elsewhere.
// Polls the API (~10 times a second) and draws four generic widgets on canvases:
// plot (time series), image (with point overlays), arena (2-D scene), table.
"use strict";

const POLL_MS = 100;
const PALETTE = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2",
                 "#7f7f7f", "#bcbd22", "#17becf"];
const TOKEN = new URLSearchParams(location.search).get("token");
const $ = (id) => document.getElementById(id);

const S = { graph: null, state: null, widgets: [], dt: 1, lastTick: null, dirty: true, seeking: false };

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
  const data = await resp.json();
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

function flat(v) {
  if (Array.isArray(v)) return v.flat(Infinity);
  return [v];
}

function fmt(x) {
  if (x === null || x === undefined) return "NaN";
  if (typeof x !== "number") return String(x);
  if (Number.isInteger(x)) return String(x);
  const a = Math.abs(x);
  return a !== 0 && (a < 1e-3 || a >= 1e5) ? x.toExponential(3) : x.toFixed(4).replace(/0+$/, "").replace(/\.$/, "");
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

function size(info) { return info.shape.reduce((a, b) => a * b, 1); }

// -- widgets --------------------------------------------------------------------------------
class Widget {
  constructor(spec, title) {
    this.spec = spec;
    this.root = el("div", { class: "widget " + spec.type, "data-type": spec.type });
    const close = el("button", { class: "close", title: "remove", onclick: () => removeWidget(this) }, "×");
    this.root.append(close, el("h3", {}, spec.title || title || ""));
  }
  names() { return []; }
  update() {}
}

class PlotWidget extends Widget {
  constructor(spec) {
    super(spec, (spec.signals || []).join(", "));
    this.window = spec.window || 20;
    this.canvas = el("canvas", { width: 560, height: 200 });
    this.legend = el("div", { class: "legend" });
    this.root.append(this.canvas, this.legend);
    this.samples = [];          // [time s, {name: flat values}]
    this.root.dataset.samples = "0";
    this.root.dataset.signals = (spec.signals || []).join(",");
    if (!(spec.signals || []).length) this.root.append(el("div", { class: "note" }, "nothing to plot (not recorded?)"));
  }
  names() { return this.spec.signals || []; }
  setHistory(h, now) {                 // replay: the recorded window up to the cursor
    this.samples = h.time.map((t, i) => {
      const row = {};
      for (const n of this.names()) if (h.values[n]) row[n] = h.values[n][i];
      return [t, row];
    });
    this.root.dataset.samples = String(this.samples.length);
    this.draw(now);
  }
  update(values, time) {
    if (time === null || S.state.mode === "replay") return;
    while (this.samples.length && this.samples[this.samples.length - 1][0] > time) this.samples.pop();  // seek back
    const last = this.samples[this.samples.length - 1];
    const row = {};
    for (const n of this.names()) if (values[n]) row[n] = flat(values[n].value);
    if (last && last[0] === time) last[1] = row; else this.samples.push([time, row]);
    while (this.samples.length > 1 && this.samples[0][0] < time - this.window * 1.5) this.samples.shift();
    this.root.dataset.samples = String(this.samples.length);
    this.draw(time);
  }
  lines() {             // [signal, flat index, label]: every element, or one component of the last axis
    const out = [], c = this.spec.component;
    for (const n of this.names()) {
      const info = S.graph.outputs[n], shape = info ? info.shape : [];
      const total = shape.reduce((a, b) => a * b, 1), last = shape.length ? shape[shape.length - 1] : 1;
      const idx = [];
      if (c === undefined) for (let j = 0; j < total; j++) idx.push(j);
      else for (let j = c; j < total; j += last) idx.push(j);
      for (const j of idx.slice(0, 16)) {
        const label = total === 1 ? n : c !== undefined && idx.length === 1 ? `${n}[${c}]` : `${n}[${j}]`;
        out.push([n, j, label]);
      }
    }
    return out;
  }
  draw(now) {
    const c = this.canvas, g = c.getContext("2d");
    const W = c.width, H = c.height, L = 52, R = 8, T = 8, B = 22;
    g.clearRect(0, 0, W, H);
    const t0 = now - this.window, lines = this.lines();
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
    const x = (t) => L + (t - t0) / this.window * (W - L - R);
    const y = (v) => T + (hi - v) / (hi - lo) * (H - T - B);
    g.strokeStyle = "#e5e7eb"; g.fillStyle = "#6b7280"; g.font = "10px system-ui"; g.lineWidth = 1;
    const step = niceStep((hi - lo) / 5);
    for (let v = Math.ceil(lo / step) * step; v <= hi; v += step) {
      const yy = y(v);
      g.beginPath(); g.moveTo(L, yy); g.lineTo(W - R, yy); g.stroke();
      g.textAlign = "right"; g.fillText(fmt(Number(v.toPrecision(6))), L - 4, yy + 3);
    }
    g.textAlign = "center";
    const tstep = niceStep(this.window / 5);
    for (let t = Math.ceil(t0 / tstep) * tstep; t <= now; t += tstep) {
      if (t >= 0 && x(t) < W - R - 14) g.fillText(fmt(Number(t.toPrecision(6))) + " s", x(t), H - 6);
    }
    g.strokeStyle = "#9ca3af"; g.strokeRect(L, T, W - L - R, H - T - B);
    lines.forEach(([n, j], i) => {
      g.strokeStyle = PALETTE[i % PALETTE.length]; g.lineWidth = 1.5; g.beginPath();
      let pen = false;
      for (const [t, row] of this.samples) {
        const v = row[n] && row[n][j];
        if (t < t0 || typeof v !== "number" || !isFinite(v)) { pen = false; continue; }
        if (pen) g.lineTo(x(t), y(v)); else { g.moveTo(x(t), y(v)); pen = true; }
      }
      g.stroke();
    });
    const key = lines.map(([, , label], i) => `${i}:${label}`).join("|");
    if (key !== this.legendKey) {
      this.legendKey = key;
      this.legend.replaceChildren(...lines.map(([, , label], i) => {
        const s = el("span", {}, label); s.style.setProperty("--c", PALETTE[i % PALETTE.length]); return s;
      }));
    }
  }
}

class ImageWidget extends Widget {
  constructor(spec) {
    super(spec, spec.image);
    this.img = el("img", { alt: spec.image });
    this.overlay = el("canvas", { width: 10, height: 10 });
    const wrap = el("div", { class: "imgwrap" }, this.img, this.overlay);
    wrap.style.width = "560px";
    this.root.append(wrap);
    this.loading = false;
    this.shownTick = null;
    this.img.addEventListener("load", () => { this.loading = false; this.drawOverlays(); });
    this.img.addEventListener("error", () => { this.loading = false; });
    const info = S.graph.outputs[spec.image];
    if (!info) this.root.append(el("div", { class: "note" }, "this image is not in the recording"));
    const legend = el("div", { class: "legend" });
    (spec.overlays || []).forEach((o, i) => {
      const s = el("span", {}, `${o.marker || "cross"}: ${o.label || o.output}`);
      s.style.setProperty("--c", colorOf(o, i)); legend.append(s);
    });
    this.root.append(legend);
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
      for (const name of o.outputs || []) {
        const v = this.values[name];
        if (!v) continue;
        const pts = v.shape.length === 1 ? [v.value] : v.value;
        for (const p of pts) marker(g, p[0], p[1], o.marker || "cross", colorOf(o, i), (o.size || 10) * w / 640);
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
    const [x0, y0, x1, y1] = this.bounds, side = 520;
    const aspect = (y1 - y0) / (x1 - x0);
    this.canvas = el("canvas", { width: side, height: Math.round(side * aspect) });
    this.root.append(this.canvas);
    const legend = el("div", { class: "legend" });
    for (const [i, layer] of (spec.layers || []).entries()) {
      if (layer.labels) layer.labels.forEach((lab, j) => {
        const s = el("span", {}, lab); s.style.setProperty("--c", colorOf(layer, j)); legend.append(s);
      });
      else if (layer.label) {
        const s = el("span", {}, layer.label); s.style.setProperty("--c", colorOf(layer, i)); legend.append(s);
      }
    }
    this.root.append(legend);
    this.values = {};
    this.draw();
  }
  names() { return (this.spec.layers || []).flatMap((l) => l.outputs || []); }
  update(values) { this.values = values; this.draw(); }
  data(layer) {
    if ("value" in layer) return layer.value === null ? [] : [layer.value];
    return (layer.outputs || []).map((n) => this.values[n] && this.values[n].value).filter((v) => v !== undefined);
  }
  draw() {
    const c = this.canvas, g = c.getContext("2d"), [x0, y0, x1, y1] = this.bounds;
    const sx = c.width / (x1 - x0), sy = c.height / (y1 - y0);
    const X = (x) => (x - x0) * sx, Y = (y) => (y1 - y) * sy;     // world y up, canvas y down
    g.clearRect(0, 0, c.width, c.height);
    g.fillStyle = "#fbfbf8"; g.fillRect(0, 0, c.width, c.height);
    g.strokeStyle = "#9ca3af"; g.lineWidth = 1; g.strokeRect(0.5, 0.5, c.width - 1, c.height - 1);
    const ok = (p) => Array.isArray(p) && typeof p[0] === "number" && typeof p[1] === "number";
    for (const layer of this.spec.layers || []) {
      const sets = this.data(layer);
      sets.forEach((value, k) => {
        // a colour list goes per output when a layer has several, else per row (or rectangle)
        const perOutput = layer.outputs && layer.outputs.length > 1;
        const color = (i) => colorOf(layer, perOutput ? k : i);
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
          g.fillStyle = color(k); g.strokeStyle = color(k); g.globalAlpha = 0.12; g.beginPath();
          value.forEach((p, j) => (j ? g.lineTo(X(p[0]), Y(p[1])) : g.moveTo(X(p[0]), Y(p[1]))));
          g.closePath(); g.fill(); g.globalAlpha = 0.6; g.lineWidth = 1; g.stroke(); g.globalAlpha = 1;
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
    this.root.append(this.table);
    this.cells = {};
    for (const n of spec.signals || []) {
      const v = el("td", { class: "v" }, "");
      this.cells[n] = v;
      const info = S.graph.outputs[n];
      this.table.append(el("tr", {}, el("td", {}, n), el("td", {}, info ? `(${info.shape.join(", ")})` : ""), v));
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

const KINDS = { plot: PlotWidget, image: ImageWidget, arena: ArenaWidget, table: TableWidget };

function addWidget(spec) {
  const w = new KINDS[spec.type](spec);
  S.widgets.push(w);
  $("widgets").append(w.root);
  S.dirty = true;
  return w;
}

function removeWidget(w) {
  S.widgets = S.widgets.filter((x) => x !== w);
  w.root.remove();
}

function showOutput(name) {
  const info = S.graph.outputs[name];
  if (!info) return;
  if (isImage(info)) addWidget({ type: "image", image: name, overlays: [] });
  else if (size(info) <= 16) addWidget({ type: "plot", signals: [name] });
  else addWidget({ type: "table", signals: [name] });
  poll();
}

// -- the graph panel ------------------------------------------------------------------------
function buildTree(graph) {
  const root = { groups: new Map(), modules: [] };
  for (const m of graph.modules) {
    let node = root;
    if (m.group) for (const part of m.group.split(".")) {
      if (!node.groups.has(part)) node.groups.set(part, { groups: new Map(), modules: [] });
      node = node.groups.get(part);
    }
    node.modules.push(m);
  }
  const render = (node, into) => {
    for (const m of node.modules) {
      const outs = el("div", { class: "outputs" });
      for (const o of m.outputs) {
        const short = o.slice(m.name.length + 1);
        outs.append(el("span", { class: "output", "data-output": o, title: o, onclick: () => showOutput(o) }, short));
      }
      into.append(el("div", { class: "module", "data-module": m.name },
        el("span", { class: "name" }, m.name.split(".").pop()), " ", el("span", { class: "cls" }, m.class), outs));
    }
    for (const [name, child] of node.groups) {
      const d = el("details", { "data-group": name }, el("summary", {}, name));
      render(child, d);
      into.append(d);
    }
  };
  $("tree").replaceChildren();
  render(root, $("tree"));
  $("connections").replaceChildren(...graph.connections.map((c) =>
    el("div", {}, `${c.from} → ${c.to}${c.delay ? ` (delay ${c.delay})` : ""}`)));
}

// -- parameters -----------------------------------------------------------------------------
async function loadParams() {
  const r = await api("/api/params");
  const box = $("params");
  const names = Object.keys(r.data);
  if (!names.length) { box.replaceChildren(el("p", { class: "hint" }, "no run-time parameters")); return; }
  const readonly = S.state && S.state.mode === "replay";
  for (const name of names) {
    const p = r.data[name];
    let field = box.querySelector(`[data-param="${CSS.escape(name)}"]`);
    if (!field) {
      if (p.choices) {
        field = el("select", { "data-param": name });
        for (const c of p.choices) field.append(el("option", { value: c }, c));
      } else field = el("input", { "data-param": name, type: "text" });
      if (readonly) field.disabled = true;
      field.addEventListener("change", () => setParam(name, field));
      box.append(el("div", { class: "param", title: `${p.type}: ${p.doc || ""}` }, el("label", {}, name), field));
    }
    if (document.activeElement !== field) field.value = p.value === null ? "" : String(p.value);
  }
}

async function setParam(name, field) {
  const err = $("param-error");
  const sent = field.value;
  const r = await api("/api/params", { [name]: sent });
  if (r.ok) {
    err.classList.add("hidden");
    field.classList.add("changed");
    setTimeout(() => field.classList.remove("changed"), 1200);
    field.dataset.applied = String(r.data.applied[name]);
    if (field.value === sent) field.value = field.dataset.applied;   // unless typed over meanwhile
  } else {
    err.textContent = r.data.error;
    err.classList.remove("hidden");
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

function showState(st) {
  S.state = st;
  $("state").textContent = st.state;
  $("state").className = "badge state " + st.state;
  $("tick").textContent = st.tick;
  $("clock").textContent = (st.time || 0).toFixed(2) + " s";
  $("rate").textContent = (st.ticks_per_s || 0).toFixed(st.ticks_per_s >= 100 ? 0 : 1) + " ticks/s";
  const ended = st.state === "stopped";
  for (const id of ["play", "pause", "step"]) $(id).disabled = ended;
  $("stop").disabled = ended;
  if (st.mode === "live") {
    $("realtime").checked = !!st.realtime;
    $("realtime").disabled = ended;
    if (ended) message(st.reason ? `The run has ended (${st.reason}); the recording is complete up to tick ${st.tick}.`
                                 : "The run has ended.");
  } else {
    const tl = $("timeline");
    tl.min = st.first_tick; tl.max = st.first_tick + Math.max(0, st.ticks - 1);
    if (!S.seeking) tl.value = st.tick;
    $("timeline-label").textContent = `tick ${st.tick} / ${st.first_tick + st.ticks - 1}` +
      (st.status && st.status !== "complete" ? ` (${st.status})` : "");
    if (ended) message("The viewer has stopped.");
  }
}

let polling = false;
async function poll() {
  if (polling) return;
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
      const plots = S.widgets.filter((w) => w instanceof PlotWidget && w.names().length);
      if (st.data.mode === "replay" && plots.length && time !== null) {
        const hn = [...new Set(plots.flatMap((w) => w.names()))];
        const span = Math.max(...plots.map((w) => w.window));
        const h = await api(`/api/history?seconds=${span}&names=` + hn.map(encodeURIComponent).join(","));
        if (h.ok) for (const w of plots) w.setHistory(h.data, time);
      }
    }
  } catch (e) {
    message("lost the connection to the server");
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
  $("variant").onchange = async () => {
    await control({ action: "open", variant: $("variant").value });
    location.reload();
  };
  const tl = $("timeline");
  tl.addEventListener("input", () => { S.seeking = true; control({ action: "seek", tick: Number(tl.value) }); });
  tl.addEventListener("change", () => { S.seeking = false; });
  buildTree(g.data);
  if (st.data.mode === "replay" && st.data.variants && st.data.variants.length) {
    $("variant-box").classList.remove("hidden");
    $("variant").replaceChildren(...st.data.variants.map((v) => el("option", { value: v }, v)));
    $("variant").value = st.data.variant;
  }
  for (const v of g.data.views || []) if (KINDS[v.type]) addWidget(v);
  await loadParams();
  setInterval(poll, POLL_MS);
  setInterval(loadParams, 2000);
  poll();
  document.body.dataset.ready = "true";      // everything is wired (tests and scripts wait for this)
}

start();
