// The mission report's viewer: plain SVG, no library. Everything follows one tick index (the slider).
"use strict";
(function () {
  const D = JSON.parse(document.getElementById("data").textContent);
  const NS = "http://www.w3.org/2000/svg";
  const unit = D.unit === "s" ? " s" : " ticks";
  const last = D.ticks.length - 1;
  const slider = document.getElementById("slider");
  let current = 0, timer = null;

  function el(tag, attrs, parent, text) {
    const e = document.createElementNS(NS, tag);
    for (const k in attrs) e.setAttribute(k, attrs[k]);
    if (text !== undefined) e.textContent = text;
    if (parent) parent.appendChild(e);
    return e;
  }
  function fmt(t) { return D.unit === "s" ? t.toFixed(2) + " s" : "tick " + t; }
  function indexAt(time) {  // the last tick at or before `time`
    let lo = 0, hi = last;
    while (lo < hi) { const mid = (lo + hi + 1) >> 1; if (D.times[mid] <= time + 1e-9) lo = mid; else hi = mid - 1; }
    return lo;
  }

  // ---- summary -------------------------------------------------------------------------------
  function summary() {
    const s = D.summary, box = document.getElementById("summary");
    const parts = [[s.success ? "SUCCEEDED" : "FAILED", s.success ? "badge ok" : "badge bad"], [s.message, ""]];
    if (s.completed) parts.push(["completed: " + (s.completed.join(", ") || "nothing"), ""]);
    if (s.objects_in_box) parts.push(["in the box: " + (s.objects_in_box.join(", ") || "nothing"), ""]);
    if (s.constraint_violations) parts.push(["violations: " + (s.constraint_violations.join(", ") || "none"), ""]);
    parts.push([D.ticks.length + " ticks, " + fmt(D.times[last]), ""]);
    for (const [text, cls] of parts) { const sp = document.createElement("span"); sp.className = cls; sp.textContent = text; box.appendChild(sp); }
  }

  // ---- timeline (Gantt of attempts per arm) ----------------------------------------------------
  const T = { left: 90, right: 16, top: 8, row: 30 };
  let tScale = null;
  function timeline() {
    const svg = document.getElementById("timeline");
    const rows = [];
    for (const s of D.spans) for (const a of (s.arms || "no arm").split("+")) if (!rows.includes(a)) rows.push(a);
    rows.sort();
    const width = Math.max(600, svg.parentElement.clientWidth - 24), end = Math.max(D.times[last], 1e-6);
    const height = T.top + rows.length * T.row + 24;
    svg.setAttribute("width", width); svg.setAttribute("height", height);
    tScale = (t) => T.left + (t / end) * (width - T.left - T.right);
    const axis = el("g", { class: "axis" }, svg);
    const step = niceStep(end);
    for (let t = 0; t <= end + 1e-9; t += step) {
      el("line", { x1: tScale(t), x2: tScale(t), y1: T.top, y2: height - 18 }, axis);
      el("text", { x: tScale(t), y: height - 4, "text-anchor": "middle" }, axis, D.unit === "s" ? +t.toFixed(2) + " s" : String(Math.round(t)));
    }
    rows.forEach((a, r) => el("text", { x: 6, y: T.top + r * T.row + 19 }, svg, a === "no arm" ? a : a + " arm"));
    D.spans.forEach((s, k) => {
      for (const a of (s.arms || "no arm").split("+")) {
        const y = T.top + rows.indexOf(a) * T.row + 4, x = tScale(s.start), w = Math.max(3, tScale(s.end) - x);
        const bar = el("rect", { class: "attempt " + s.outcome, x: x, y: y, width: w, height: T.row - 8,
          "data-subtask": s.subtask, "data-outcome": s.outcome, "data-reason": s.reason, "data-index": s.end_index, "data-k": k }, svg);
        el("title", {}, bar, s.subtask + " attempt " + s.attempt + " (" + (s.arms || "no") + " arm), " +
          fmt(s.start) + " to " + fmt(s.end) + ": " + s.outcome + (s.reason ? ": " + s.reason : ""));
        bar.addEventListener("click", (ev) => { ev.stopPropagation(); show(s.end_index); });
        if (w > 40) el("text", { class: "attempt-label", x: x + 4, y: y + 15 }, svg, s.subtask + (s.reason ? ": " + s.reason : ""));
      }
    });
    el("line", { id: "cursor", class: "cursor", x1: T.left, x2: T.left, y1: 2, y2: height - 16 }, svg);
    svg.addEventListener("click", (ev) => {
      const box = svg.getBoundingClientRect(), x = ev.clientX - box.left;
      show(indexAt(((x - T.left) / (width - T.left - T.right)) * end));
    });
  }
  function niceStep(end) {
    const raw = end / 10, p = Math.pow(10, Math.floor(Math.log10(raw)));
    return [1, 2, 5, 10].map((m) => m * p).find((s) => s >= raw) || raw;
  }

  // ---- the tree at a tick ---------------------------------------------------------------------
  function stateAt(i) {  // node index -> [status, message, mark] at tick index i: the changes up to i, applied in order
    const s = {};
    for (const [k, changed] of D.changes) { if (k > i) break; Object.assign(s, changed); }
    return s;
  }
  const KIND = { admissible: "{&}", selector: "{o}", sequence: "[-]", parallel: "/_/", decorator: "-^-", behaviour: "-->" };
  function tree(i) {
    const svg = document.getElementById("tree"), s = stateAt(i);
    svg.textContent = "";
    const rowH = 22, width = 640;
    svg.setAttribute("width", width); svg.setAttribute("height", D.nodes.length * rowH + 8);
    const parents = [];
    D.nodes.forEach((n, k) => {
      const [status, message, mark] = s[k] || ["INVALID", "", ""];
      const x = 8 + n.depth * 22, y = 4 + k * rowH;
      parents[n.depth] = y;
      if (n.depth > 0) el("path", { class: "tree-line", d: `M${x - 14},${parents[n.depth - 1] + 16} V${y + 9} H${x}` }, svg);
      const g = el("g", { class: "node " + status, "data-name": n.name, "data-status": status }, svg);
      const label = el("text", { x: x + 6, y: y + 14 }, g);
      el("tspan", { class: "kind" }, label, KIND[n.kind] || "-->");
      el("tspan", { class: "name", dx: 5 }, label, n.name);
      if (mark) el("tspan", { class: "mark", dx: 5 }, label, "{" + mark + "}");
      el("tspan", { class: "status", dx: 5 }, label, "[" + status + "]");
      if (message) el("tspan", { class: "msg", dx: 5 }, label, "-- " + message);
      const bb = label.getBBox();
      el("rect", { x: x, y: y + 1, width: bb.width + 12, height: rowH - 4 }, g, undefined);
      g.insertBefore(g.lastChild, label);
      svg.setAttribute("width", Math.max(+svg.getAttribute("width"), x + bb.width + 24));
    });
    document.getElementById("tree-tick").textContent = "at tick " + D.ticks[i] + ", " + fmt(D.times[i]);
  }

  // ---- camera frames --------------------------------------------------------------------------
  function frames(i) {
    if (!D.frames.length) { document.getElementById("frames").hidden = true; document.getElementById("no-frames").hidden = false; return; }
    const t = D.times[i];
    let k = 0; while (k + 1 < D.frames.length && D.frames[k + 1].t <= t + 1e-9) k++;
    const f = D.frames[k];
    document.getElementById("overview").src = f.overview;
    document.getElementById("head-figure").hidden = !f.head;
    if (f.head) document.getElementById("head").src = f.head;
  }

  // ---- the learned structure ------------------------------------------------------------------
  const S = { w: 210, gap: 50, line: 15 };
  let subtaskBoxes = {};
  function structure() {
    const svg = document.getElementById("structure");
    const subs = D.structure.subtasks, prec = D.structure.precedence;
    const layer = {};
    subs.forEach((s) => (layer[s.name] = 0));
    for (let round = 0; round < subs.length; round++)
      for (const [a, b] of prec) if (a in layer && b in layer) layer[b] = Math.max(layer[b], layer[a] + 1);
    const columns = {};
    subs.forEach((s) => (columns[layer[s.name]] = columns[layer[s.name]] || []).push(s));
    let height = 0;
    const defs = el("defs", {}, svg), marker = el("marker", { id: "arrow", viewBox: "0 0 10 10", refX: 10, refY: 5, markerWidth: 7, markerHeight: 7, orient: "auto" }, defs);
    el("path", { d: "M0,0 L10,5 L0,10 z", fill: "#2f6fd6" }, marker);
    const boxes = {};
    Object.keys(columns).forEach((c) => {
      let y = 8;
      for (const s of columns[c]) {
        const lines = s.threads.map((t, k) => (s.threads.length > 1 ? "thread " + (k + 1) + ": " : "") + t.join(" -> "));
        const h = 22 + lines.length * S.line + 6, x = 8 + c * (S.w + S.gap);
        const g = el("g", { class: "sub", "data-name": s.name }, svg);
        el("rect", { x: x, y: y, width: S.w, height: h }, g);
        el("text", { class: "title", x: x + 8, y: y + 16 }, g, s.name + " (" + s.kind + ")");
        lines.forEach((l, k) => el("text", { class: "thread", x: x + 8, y: y + 32 + k * S.line }, g, l.length > 34 ? l.slice(0, 33) + "..." : l));
        boxes[s.name] = { x: x, y: y, h: h, g: g };
        y += h + 14;
      }
      height = Math.max(height, y);
    });
    for (const [a, b] of prec) {
      if (!(a in boxes) || !(b in boxes)) continue;
      const p = boxes[a], q = boxes[b], x1 = p.x + S.w, y1 = p.y + p.h / 2, x2 = q.x, y2 = q.y + q.h / 2;
      const e = el("path", { class: "edge", d: `M${x1},${y1} C${x1 + S.gap / 2},${y1} ${x2 - S.gap / 2},${y2} ${x2},${y2}` }, svg);
      el("title", {}, e, a + " before " + b);
    }
    svg.setAttribute("width", 16 + Object.keys(columns).length * (S.w + S.gap)); svg.setAttribute("height", height + 4);
    subtaskBoxes = boxes;
  }
  function structureAt(i) {
    let sel = { done: [], running: [], deferred: {} };
    for (const [k, s] of D.selector) { if (k > i) break; sel = s; }
    for (const name in subtaskBoxes) {
      const cls = sel.done.includes(name) ? "done" : sel.running.includes(name) ? "running" : name in sel.deferred ? "deferred" : "";
      subtaskBoxes[name].g.setAttribute("class", "sub " + cls);
    }
  }

  // ---- events ---------------------------------------------------------------------------------
  function events() {
    const list = document.getElementById("events");
    D.events.forEach((e) => {
      const li = document.createElement("li");
      li.className = e.kind; li.dataset.index = e.index;
      li.textContent = fmt(e.time) + "  " + e.text;
      li.addEventListener("click", () => show(e.index));
      list.appendChild(li);
    });
  }
  function eventsAt(i) {
    let latest = null;
    for (const li of document.getElementById("events").children) {
      const past = +li.dataset.index <= i;
      li.classList.toggle("past", past); li.classList.toggle("future", !past); li.classList.remove("current");
      if (past) latest = li;
    }
    if (latest) latest.classList.add("current");
  }

  // ---- one index drives everything ------------------------------------------------------------
  function show(i) {
    current = Math.max(0, Math.min(last, i));
    slider.value = current;
    document.getElementById("now").textContent = "tick " + D.ticks[current] + " of " + D.ticks[last] + ", " + fmt(D.times[current]);
    const c = document.getElementById("cursor"), x = tScale(D.times[current]);
    c.setAttribute("x1", x); c.setAttribute("x2", x);
    tree(current); frames(current); structureAt(current); eventsAt(current);
  }
  function jump(direction) {
    const idx = D.events.map((e) => e.index).filter((k) => (direction > 0 ? k > current : k < current));
    if (idx.length) show(direction > 0 ? Math.min(...idx) : Math.max(...idx));
  }
  function play() {
    const button = document.getElementById("play");
    if (timer) { clearInterval(timer); timer = null; button.textContent = "play"; return; }
    button.textContent = "pause";
    const wall = performance.now(), from = current >= last ? 0 : current, t0 = D.times[from];
    timer = setInterval(() => {
      const i = D.unit === "s" ? indexAt(t0 + (performance.now() - wall) / 1000) : from + Math.round((performance.now() - wall) / 20);
      show(i);
      if (i >= last) play();
    }, 50);
  }

  summary(); timeline(); structure(); events();
  slider.max = last;
  slider.addEventListener("input", () => show(+slider.value));
  document.getElementById("prev").addEventListener("click", () => jump(-1));
  document.getElementById("next").addEventListener("click", () => jump(1));
  document.getElementById("play").addEventListener("click", play);
  document.addEventListener("keydown", (ev) => {
    if (ev.target === slider && !ev.shiftKey) return;
    if (ev.key === "ArrowRight") { ev.preventDefault(); ev.shiftKey ? jump(1) : show(current + 1); }
    if (ev.key === "ArrowLeft") { ev.preventDefault(); ev.shiftKey ? jump(-1) : show(current - 1); }
    if (ev.key === " ") { ev.preventDefault(); play(); }
  });
  const first = D.events.find((e) => e.kind !== "started");
  show(first ? first.index : 0);
  window.report = { show: show, data: D, unit: unit };
})();
