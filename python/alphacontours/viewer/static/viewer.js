// alphacontours viewer: the page. Plain JavaScript, no dependencies, no network beyond
// the local server that served it. Coordinates are the sketch's own (SVG: y down); the
// canvas shows them with y down, as an SVG viewer would.
"use strict";

(function () {
  const $ = (sel, root) => (root || document).querySelector(sel);
  const dpr = () => window.devicePixelRatio || 1;

  // ------------------------------------------------------------------ state
  const S = {
    sketches: [],          // per sketch: see initSketch
    panels: [],            // {sketch, kind: "shape" | "point-cloud", el, canvas, stats}
    opts: { gaps: true, holes: false, pieces: false, strokes: true, baseline: false,
            corr: true, mode: "heat" },
    heatFrac: 0.1,         // spread sqrt(4 t) as a fraction of the diagonal
    meshes: {},            // mesh_id -> {vertices, triangles}
    fmap: null,            // {strokes: [[...], [...]], colors: [[...], [...]]}
    client: Math.random().toString(36).slice(2, 12),  // numbers our requests apart
    drawCount: 0,
    syncDraw: false,       // true: drawing waits for the pixels (for timing)
    errors: 0,
  };
  window.acViewer = S;     // for the tests and the curious

  // ------------------------------------------------------------------ helpers
  function fmt(v, d) {
    if (v === null || v === undefined || !isFinite(v)) return "–";
    const a = Math.abs(v);
    if (a !== 0 && (a >= 1e5 || a < 1e-3)) return v.toExponential(d === undefined ? 3 : d - 1);
    return v.toPrecision(d === undefined ? 4 : d).replace(/\.?0+$/, (m) => (m.includes(".") ? "" : m));
  }
  function ms(s) { return (1000 * s).toFixed(0) + " ms"; }

  function showError(msg) {
    const el = $("#error");
    el.textContent = msg;
    el.hidden = false;
    S.errors += 1;
    S.lastError = msg;
  }
  function clearError() { $("#error").hidden = true; }
  function status(text) { $("#status").textContent = text; }

  class Superseded extends Error {}

  // A JSON request. 4xx/5xx: the server's message is shown on the page and an Error is
  // thrown; 409 (superseded by a newer request) is silent.
  async function api(url, opts) {
    let r;
    try {
      r = await fetch(url, opts);
    } catch (e) {
      if (e.name === "AbortError") throw new Superseded();
      showError("cannot reach the viewer server (" + e.message + ")");
      throw e;
    }
    let doc = null;
    try { doc = await r.json(); } catch (e) { doc = null; }
    if (r.status === 409) throw new Superseded();
    if (!r.ok) {
      const msg = (doc && doc.error) || ("HTTP " + r.status);
      showError(msg + " (HTTP " + r.status + ")");
      throw new Error(msg);
    }
    return doc;
  }
  function quiet(p) { return p.catch((e) => { if (!(e instanceof Superseded)) console.warn(e); }); }

  // Arrays come base64-encoded ({dtype, b64}, little-endian), point lists as one such
  // array plus offsets (see session.packed / packed_ragged).
  const DTYPES = { f64: Float64Array, f32: Float32Array, i32: Int32Array, u8: Uint8Array };
  function unpack(x) {
    if (Array.isArray(x)) return Float64Array.from(x);
    const bin = atob(x.b64), u8 = new Uint8Array(bin.length);
    for (let i = 0; i < bin.length; i++) u8[i] = bin.charCodeAt(i);
    return new DTYPES[x.dtype](u8.buffer);
  }
  function unpackRagged(x) {
    const a = unpack(x), o = x.offsets, out = [];
    for (let i = 0; i + 1 < o.length; i++) out.push(a.subarray(2 * o[i], 2 * o[i + 1]));
    return out;
  }

  // ------------------------------------------------------------------ colours
  // Heat: log scale over four decades of u / max u, pale to dark red; no heat (a piece the
  // source cannot reach) light grey.
  const HEAT_STOPS = [
    [0.0, [238, 243, 251]], [0.25, [253, 224, 160]], [0.5, [251, 154, 60]],
    [0.75, [224, 65, 42]], [1.0, [122, 11, 37]],
  ];
  const HEAT_BINS = 64;
  const HEAT_LUT = [];
  for (let b = 0; b < HEAT_BINS; b++) {
    const t = b / (HEAT_BINS - 1);
    let k = 0;
    while (k < HEAT_STOPS.length - 2 && t > HEAT_STOPS[k + 1][0]) k++;
    const [t0, c0] = HEAT_STOPS[k], [t1, c1] = HEAT_STOPS[k + 1];
    const f = (t - t0) / (t1 - t0);
    HEAT_LUT.push("rgb(" + c0.map((c, i) => Math.round(c + f * (c1[i] - c))).join(",") + ")");
  }
  function heatBin(u) {
    if (!(u > 0)) return -1;
    const v = 1 + Math.log10(u) / 4;
    return Math.max(0, Math.min(HEAT_BINS - 1, Math.round(v * (HEAT_BINS - 1))));
  }
  const PIECE_COLORS = ["#b9d3f0", "#f6c9a8", "#bfe3c0", "#e7c3e8", "#f4e3a1", "#b8e2e3",
                        "#f2b9bf", "#d5cdf3", "#d9e6a9", "#f0cfe0"];
  const SHAPE_FILL = "#cfe0f5", SHAPE_LINE = "#2f5f9e", GAP_COLOR = "rgba(232,89,12,0.55)";

  // ------------------------------------------------------------------ sketches
  function initSketch(info) {
    const sk = {
      info, index: info.index, name: info.name, step: info.default_step,
      auto: info.automatic_alpha, alpha: info.automatic_alpha,
      strokes: unpackRagged(info.strokes), nSamples: info.n_samples,
      shape: null, seq: 0, inflight: false, pending: false, lastRoundTrip: null,
      heat: {}, heatSource: null, handles: [], deformed: null, arapSeq: 0,
      arapInflight: false, arapPending: false, view: null, live: true,
    };
    const el = document.importNode($("#tpl-sketch").content, true).firstElementChild;
    el.id = "sketch-" + sk.index;
    $(".sk-name", el).textContent = (S.nSketches > 1 ? (sk.index === 0 ? "A · " : "B · ") : "") + sk.name;
    sk.el = el;
    sk.slider = $(".alpha", el);
    sk.slider.id = "alpha-" + sk.index;
    $(".stat-area", el).id = "stat-area-" + sk.index;
    $(".stat-pieces", el).id = "stat-pieces-" + sk.index;
    $(".stat-holes", el).id = "stat-holes-" + sk.index;
    $(".alpha-value", el).id = "alpha-value-" + sk.index;
    const stepIn = $(".step", el);
    stepIn.id = "step-" + sk.index;
    stepIn.value = fmt(sk.step, 4);
    sk.slider.addEventListener("input", () => {
      sk.dragging = true;
      sk.alpha = sliderAlpha(sk);
      showAlpha(sk);
      if (sk.live) requestShape(sk);
    });
    sk.slider.addEventListener("change", () => { sk.dragging = false; sk.alpha = sliderAlpha(sk); showAlpha(sk); requestShape(sk, true); });
    $(".btn-auto", el).addEventListener("click", () => { sk.alpha = sk.auto; setSlider(sk); requestShape(sk, true); });
    const applyStep = (v) => { setStep(sk, v); };
    stepIn.addEventListener("change", () => applyStep(parseFloat(stepIn.value)));
    $(".step-down", el).addEventListener("click", () => applyStep(sk.step / Math.SQRT2));
    $(".step-up", el).addEventListener("click", () => applyStep(sk.step * Math.SQRT2));
    el.querySelectorAll(".downloads button").forEach((b) =>
      b.addEventListener("click", () => download(sk, b.dataset.format)));
    $("#sketch-controls").appendChild(el);
    setSlider(sk);
    $(".stat-samples", el).textContent = sk.nSamples;
    return sk;
  }

  // slider position 0..1000 <-> alpha in [auto / 4, 4 auto], log scale
  function sliderAlpha(sk) { return sk.auto * Math.pow(4, (sk.slider.value - 500) / 500); }
  function setSlider(sk) {
    const v = 500 + 500 * Math.log(sk.alpha / sk.auto) / Math.log(4);
    sk.slider.value = Math.max(0, Math.min(1000, Math.round(v)));
    showAlpha(sk);
  }
  function showAlpha(sk) {
    $(".alpha-value", sk.el).textContent = fmt(sk.alpha) + "  (" + fmt(sk.alpha / sk.auto, 3) + "× auto)";
    $(".alpha-lo", sk.el).textContent = fmt(sk.auto / 4);
    $(".alpha-hi", sk.el).textContent = fmt(sk.auto * 4);
  }

  async function setStep(sk, step) {
    if (!(step > 0)) { showError("step: expected a positive number"); return; }
    const factor = sk.alpha / sk.auto;
    try {
      const doc = await api(`/api/strokes?sketch=${sk.index}&step=${step}`);
      clearError();
      sk.step = doc.step; sk.auto = doc.automatic_alpha; sk.alpha = factor * sk.auto;
      sk.strokes = unpackRagged(doc.strokes); sk.nSamples = doc.n_samples;
      $(".stat-samples", sk.el).textContent = sk.nSamples;
      resetDerived(sk);
      setSlider(sk);
      requestShape(sk, true);
    } catch (e) { /* shown */ }
    $(".step", sk.el).value = fmt(sk.step, 4);
  }

  function resetDerived(sk) {
    sk.heat = {}; sk.heatSource = null; sk.handles = []; sk.deformed = null;
    if (S.fmap) S.fmap = null;
  }

  // ------------------------------------------------------------------ shape requests
  // One request in flight per sketch; while it runs, moves of the slider only mark the
  // newest alpha as pending, sent when the answer arrives (so dragging never queues up
  // stale work); the server also answers 409 to any request older than the newest.
  function requestShape(sk, final) {
    if (sk.inflight) { sk.pending = true; return; }
    sk.inflight = true;
    sk.pending = false;
    const alpha = sk.alpha, seq = ++sk.seq, t0 = performance.now();
    panelsOf(sk).forEach((p) => p.el.classList.add("busy"));
    const warm = final ? `&warm_t=${heatTime(sk)}` : "";
    const url = `/api/shape?sketch=${sk.index}&alpha=${alpha}&step=${sk.step}&seq=${seq}&client=${S.client}${warm}`;
    api(url).then((doc) => {
      clearError();
      if (doc.strokes) sk.strokes = unpackRagged(doc.strokes);
      doc.gaps = unpack(doc.gap_segments);
      doc.contours.forEach((c) => { c.pts = unpack(c.points); });
      sk.shape = doc;
      if (sk.deformed || sk.handles.length) { sk.deformed = null; sk.handles = []; }
      sk.heat = {};
      showStats(sk);
      const t1 = performance.now();
      drawSketch(sk);
      const t2 = performance.now();
      sk.lastRoundTrip = { total: t2 - t0, draw: t2 - t1, server: doc.shape_seconds * 1000, alpha };
      // live updates while dragging only when a round trip is fast enough
      sk.live = t2 - t0 < 250;
      status(`${sk.name}: shape ${(t1 - t0).toFixed(0)} ms (core ${ms(doc.core_seconds)}), ` +
             `draw ${(t2 - t1).toFixed(0)} ms` + (sk.live ? "" : "\nslow sketch: recomputed on release"));
      if (sk.heatSource) requestHeat(sk, sk.heatSource);
    }).catch((e) => {
      if (!(e instanceof Superseded)) sk.shape = sk.shape || null;
    }).finally(() => {
      sk.inflight = false;
      panelsOf(sk).forEach((p) => p.el.classList.remove("busy"));
      if (sk.pending || Math.abs(sk.alpha - alpha) > 1e-12 * alpha) requestShape(sk, !sk.dragging);
    });
  }

  function showStats(sk) {
    const d = sk.shape;
    $(".stat-area", sk.el).textContent = fmt(d.area, 5);
    $(".stat-pieces", sk.el).textContent = d.pieces;
    $(".stat-holes", sk.el).textContent = d.holes;
    $(".stat-area", sk.el).dataset.value = d.area;
    $(".alpha-value", sk.el).dataset.value = d.alpha;
  }

  // ------------------------------------------------------------------ heat
  function heatTime(sk) {
    const d = S.heatFrac * sk.info.diagonal;
    return d * d / 4;
  }
  function showHeatTime() {
    const sk = S.sketches[0];
    if (!sk) return;
    $("#heat-time-value").textContent = "t = " + fmt(heatTime(sk), 3) + "  (spread ≈ " + fmt(100 * S.heatFrac, 2) + "% of diag.)";
  }

  function requestHeat(sk, p) {
    sk.heatSource = p;
    if (sk.deformed) { sk.deformed = null; sk.handles = []; }
    const kinds = ["shape"].concat(S.opts.baseline ? ["point-cloud"] : []);
    const t = heatTime(sk);
    kinds.forEach((kind) => {
      const mid = kind === "shape" ? sk.shapeMeshId || "" : "";
      const url = `/api/heat?sketch=${sk.index}&alpha=${sk.alpha}&step=${sk.step}` +
        `&x=${p[0]}&y=${p[1]}&t=${t}&laplacian=${kind}&mesh_id=${encodeURIComponent(mid)}`;
      const t0 = performance.now();
      panelsOf(sk).forEach((q) => q.el.classList.add("busy"));
      quiet(api(url).then((doc) => {
        clearError();
        if (doc.vertices && doc.triangles) {
          S.meshes[doc.mesh_id] = { vertices: unpack(doc.vertices), triangles: unpack(doc.triangles) };
          const ids = Object.keys(S.meshes);  // keep the four newest meshes
          ids.slice(0, Math.max(0, ids.length - 4)).forEach((id) => { delete S.meshes[id]; });
        }
        if (kind === "shape") sk.shapeMeshId = doc.mesh_id;
        doc.verts = doc.vertices ? unpack(doc.vertices) : null;
        doc.u = unpack(doc.u); doc.strokes_u = unpack(doc.strokes_u);
        sk.heat[kind] = doc;
        const t1 = performance.now();
        drawSketch(sk);
        const t2 = performance.now();
        sk.lastHeat = { total: t2 - t0, draw: t2 - t1, server: doc.seconds * 1000, kind };
        status(`${sk.name}: heat (${kind}) ${(t1 - t0).toFixed(0)} ms, draw ${(t2 - t1).toFixed(0)} ms, ` +
               `max u ${fmt(doc.umax, 3)}`);
      }).finally(() => panelsOf(sk).forEach((q) => q.el.classList.remove("busy"))));
    });
  }

  // ------------------------------------------------------------------ ARAP
  function requestArap(sk, final) {
    if (!sk.handles.length) return;
    if (final) sk.arapFinal = true;
    if (sk.arapInflight) { sk.arapPending = true; return; }
    final = !!sk.arapFinal && !sk.arapPending;
    sk.arapInflight = true; sk.arapPending = false; sk.arapFinal = final ? false : sk.arapFinal;
    const seq = ++sk.arapSeq, t0 = performance.now();
    const body = JSON.stringify({
      sketch: sk.index, alpha: sk.alpha, step: sk.step, seq, final, client: S.client,
      handles: sk.handles.map((h) => [h.x, h.y, h.tx, h.ty]),
    });
    quiet(api("/api/arap", { method: "POST", body, headers: { "Content-Type": "application/json" } })
      .then((doc) => {
        clearError();
        sk.deformed = { strokes: unpackRagged(doc.strokes), contours: doc.contours.map((c) => ({ kind: c.kind, pts: unpack(c.points) })) };
        const t1 = performance.now();
        drawSketch(sk);
        const t2 = performance.now();
        sk.lastArap = { total: t2 - t0, draw: t2 - t1, server: doc.seconds * 1000, first: doc.first };
        status(`${sk.name}: ARAP ${(t1 - t0).toFixed(0)} ms (${doc.iterations} iterations, ` +
               `${doc.constrained} constrained vertices${doc.first ? ", factorised" : ""}), draw ${(t2 - t1).toFixed(0)} ms`);
      })).finally(() => {
        sk.arapInflight = false;
        if (sk.arapPending || sk.arapFinal) requestArap(sk);
      });
  }

  // ------------------------------------------------------------------ fmap
  async function requestFmap(search) {
    const [a, b] = S.sketches;
    status("functional map: computing" + (search ? " (alpha line search)…" : "…"));
    const t0 = performance.now();
    try {
      const doc = await api(`/api/fmap?alpha_a=${a.alpha}&alpha_b=${b.alpha}&step_a=${a.step}` +
                            `&step_b=${b.step}&search=${search ? 1 : 0}`);
      clearError();
      if (search) {  // show the shapes at the chosen alphas
        [a, b].forEach((sk, i) => { sk.alpha = doc.alpha[i]; setSlider(sk); requestShape(sk, true); });
      }
      S.fmap = { strokes: doc.strokes.map(unpackRagged), colors: doc.colors.map(unpack) };
      S.opts.corr = true; $("#opt-corr").checked = true;
      drawAll();
      status(`functional map at α = ${fmt(doc.alpha[0])}, ${fmt(doc.alpha[1])}: ` +
             `${((performance.now() - t0) / 1000).toFixed(2)} s, relative energy ${fmt(doc.energy, 3)}, ` +
             `hits ${(100 * doc.hit_share).toFixed(0)} %`);
    } catch (e) { if (!(e instanceof Superseded)) status("functional map failed"); }
  }

  // ------------------------------------------------------------------ downloads
  async function download(sk, format) {
    const url = `/api/download?sketch=${sk.index}&alpha=${sk.alpha}&step=${sk.step}&format=${format}`;
    try {
      const r = await fetch(url);
      if (!r.ok) {
        let msg = "HTTP " + r.status;
        try { msg = (await r.json()).error; } catch (e) { /* not JSON */ }
        showError(msg + " (HTTP " + r.status + ")");
        return;
      }
      const cd = r.headers.get("Content-Disposition") || "";
      const m = /filename="([^"]+)"/.exec(cd);
      const blob = await r.blob();
      const a = document.createElement("a");
      a.href = URL.createObjectURL(blob);
      a.download = m ? m[1] : "shape." + format;
      document.body.appendChild(a); a.click(); a.remove();
      setTimeout(() => URL.revokeObjectURL(a.href), 10000);
      clearError();
    } catch (e) { showError("download failed: " + e.message); }
  }

  // ------------------------------------------------------------------ panels
  function panelsOf(sk) { return S.panels.filter((p) => p.sketch === sk); }

  function buildPanels() {
    const main = $("#panels");
    main.innerHTML = "";
    S.panels = [];
    S.sketches.forEach((sk) => {
      const kinds = ["shape"].concat(S.opts.baseline ? ["point-cloud"] : []);
      kinds.forEach((kind) => {
        const el = document.createElement("div");
        el.className = "panel";
        el.id = `panel-${sk.index}-${kind}`;
        const canvas = document.createElement("canvas");
        canvas.id = `canvas-${sk.index}-${kind}`;
        const title = document.createElement("div");
        title.className = "title";
        title.textContent = sk.name + (kind === "shape" ? "" : " · point-cloud Laplacian (baseline)");
        const legend = document.createElement("div");
        legend.className = "legend"; legend.hidden = true;
        legend.innerHTML = "<span>cold</span><i></i><span>hot</span>";
        legend.querySelector("i").style.background =
          "linear-gradient(to right," + HEAT_LUT.filter((_, i) => i % 8 === 0 || i === HEAT_BINS - 1).join(",") + ")";
        el.append(canvas, title, legend);
        main.appendChild(el);
        const panel = { sketch: sk, kind, el, canvas, legend, stats: {} };
        S.panels.push(panel);
        attachPointer(panel);
      });
    });
    const n = S.panels.length;
    const cols = n <= 1 ? 1 : n <= 2 ? 2 : n <= 4 ? 2 : 3;
    main.style.gridTemplateColumns = `repeat(${cols}, minmax(0, 1fr))`;
    S.sketches.forEach((sk) => { sk.view = null; });
    resizeAll();
  }

  function resizeAll() {
    S.panels.forEach((p) => {
      const r = p.el.getBoundingClientRect();
      p.canvas.width = Math.max(1, Math.round(r.width * dpr()));
      p.canvas.height = Math.max(1, Math.round(r.height * dpr()));
      p.w = r.width; p.h = r.height;
    });
    S.sketches.forEach((sk) => { if (!sk.view) fitView(sk); });
    drawAll();
  }

  function fitView(sk) {
    const p = panelsOf(sk)[0];
    if (!p || !p.w) return;
    const [x0, y0, x1, y1] = sk.info.bbox;
    const bw = Math.max(x1 - x0, 1e-12), bh = Math.max(y1 - y0, 1e-12);
    const scale = 0.9 * Math.min(p.w / bw, p.h / bh);
    sk.view = { scale, tx: p.w / 2 - scale * (x0 + x1) / 2, ty: p.h / 2 - scale * (y0 + y1) / 2 };
  }

  function toWorld(sk, sx, sy) { const v = sk.view; return [(sx - v.tx) / v.scale, (sy - v.ty) / v.scale]; }
  function toScreen(sk, x, y) { const v = sk.view; return [x * v.scale + v.tx, y * v.scale + v.ty]; }

  // ------------------------------------------------------------------ drawing
  function drawAll() { S.sketches.forEach(drawSketch); }
  function drawSketch(sk) { panelsOf(sk).forEach(drawPanel); }

  function pathPolyline(ctx, pts, close) {
    const n = pts.length / 2;
    if (n < 1) return;
    ctx.moveTo(pts[0], pts[1]);
    for (let i = 1; i < n; i++) ctx.lineTo(pts[2 * i], pts[2 * i + 1]);
    if (close) ctx.closePath();
  }

  function drawPanel(p) {
    const sk = p.sketch, ctx = p.canvas.getContext("2d");
    const stats = { contours: 0, contourPoints: 0, strokes: 0, heatTriangles: 0, heatNodes: 0,
                    handles: sk.handles.length, gaps: 0, pieces: 0 };
    ctx.setTransform(1, 0, 0, 1, 0, 0);
    ctx.fillStyle = "#ffffff";
    ctx.fillRect(0, 0, p.canvas.width, p.canvas.height);
    if (!sk.view) { p.stats = stats; return; }
    const v = sk.view, k = dpr();
    ctx.setTransform(k * v.scale, 0, 0, k * v.scale, k * v.tx, k * v.ty);
    const px = 1 / v.scale;  // one CSS pixel in sketch units
    ctx.lineJoin = "round"; ctx.lineCap = "round";
    const heat = p.kind === "shape" ? sk.heat.shape : sk.heat["point-cloud"];
    const deformed = p.kind === "shape" ? sk.deformed : null;

    // --- the shape (fill), or heat on its triangles
    const shape = sk.shape;
    let contours = [];
    if (deformed) contours = deformed.contours;
    else if (shape) contours = shape.contours;
    const shown = S.opts.holes ? contours.filter((c) => c.kind === "exterior") : contours;
    if (p.kind === "shape") {
      const mesh = heat && S.meshes[heat.mesh_id];
      if (heat && mesh && !deformed) {
        stats.heatTriangles = drawHeatTriangles(ctx, p, mesh, heat.u);
        if (S.opts.holes) {  // holes filled: show the holes' area in the plain fill
          ctx.beginPath();
          contours.filter((c) => c.kind === "interior").forEach((c) => pathPolyline(ctx, c.pts, true));
          ctx.fillStyle = SHAPE_FILL; ctx.fill("evenodd");
        }
      } else if (S.opts.pieces && !deformed && shape) {
        const byPiece = new Map();
        shown.forEach((c) => { const q = c.piece; if (!byPiece.has(q)) byPiece.set(q, []); byPiece.get(q).push(c); });
        byPiece.forEach((cs, q) => {
          ctx.beginPath(); cs.forEach((c) => pathPolyline(ctx, c.pts, true));
          ctx.fillStyle = PIECE_COLORS[((q % PIECE_COLORS.length) + PIECE_COLORS.length) % PIECE_COLORS.length];
          ctx.fill("evenodd");
        });
        stats.pieces = byPiece.size;
      } else {
        ctx.beginPath(); shown.forEach((c) => pathPolyline(ctx, c.pts, true));
        ctx.fillStyle = SHAPE_FILL; ctx.fill("evenodd");
      }
      ctx.beginPath(); shown.forEach((c) => pathPolyline(ctx, c.pts, true));
      ctx.strokeStyle = SHAPE_LINE; ctx.lineWidth = 1.1 * px; ctx.stroke();
      stats.contours = shown.length;
      stats.contourPoints = shown.reduce((a, c) => a + c.pts.length / 2, 0);
    } else if (shape) {
      // baseline panel: the shape's outline only, for reference
      ctx.beginPath(); shown.forEach((c) => pathPolyline(ctx, c.pts, true));
      ctx.strokeStyle = "#c5cedb"; ctx.lineWidth = 1 * px; ctx.stroke();
    }

    // --- gap segments
    if (S.opts.gaps && shape && !deformed && p.kind === "shape") {
      const g = shape.gaps;
      ctx.beginPath();
      for (let i = 0; i + 3 < g.length; i += 4) { ctx.moveTo(g[i], g[i + 1]); ctx.lineTo(g[i + 2], g[i + 3]); }
      ctx.strokeStyle = GAP_COLOR; ctx.lineWidth = 0.9 * px; ctx.stroke();
      stats.gaps = g.length / 4;
    }

    // --- strokes
    const corr = S.fmap && S.opts.corr && !deformed;
    if (deformed) {
      ctx.beginPath(); sk.strokes.forEach((s) => pathPolyline(ctx, s, false));
      ctx.strokeStyle = "rgba(90,100,115,0.25)"; ctx.lineWidth = 1 * px; ctx.stroke();
    }
    const strokes = deformed ? deformed.strokes : sk.strokes;
    if (corr) {
      drawColoredStrokes(ctx, S.fmap.strokes[sk.index], S.fmap.colors[sk.index], 2.6 * px);
    } else if (p.kind === "point-cloud" && heat) {
      ctx.beginPath(); strokes.forEach((s) => pathPolyline(ctx, s, false));
      ctx.strokeStyle = "#b9c0ca"; ctx.lineWidth = 1 * px; ctx.stroke();
      stats.heatNodes = drawHeatNodes(ctx, heat.verts, heat.u, 2.2 * px);
    } else if (S.opts.strokes) {
      ctx.beginPath(); strokes.forEach((s) => pathPolyline(ctx, s, false));
      ctx.strokeStyle = heat ? "rgba(25,25,30,0.8)" : "#15181d";
      ctx.lineWidth = (heat ? 0.9 : 1.25) * px; ctx.stroke();
    }
    stats.strokes = strokes.length;
    stats.strokePoints = strokes.reduce((a, s) => a + s.length / 2, 0);
    let cx = 0, cy = 0, n = 0;
    strokes.forEach((s) => { for (let i = 0; i < s.length; i += 2) { cx += s[i]; cy += s[i + 1]; n++; } });
    stats.strokeCentroid = n ? [cx / n, cy / n] : null;

    // --- heat source and handles (constant screen size)
    if (heat && heat.source) {
      const [x, y] = heat.source;
      ctx.beginPath(); ctx.arc(x, y, 5 * px, 0, 2 * Math.PI);
      ctx.fillStyle = "#ffffff"; ctx.fill();
      ctx.strokeStyle = "#111"; ctx.lineWidth = 2 * px; ctx.stroke();
    }
    if (p.kind === "shape") {
      sk.handles.forEach((h) => {
        ctx.beginPath(); ctx.moveTo(h.x, h.y); ctx.lineTo(h.tx, h.ty);
        ctx.strokeStyle = "rgba(42,111,219,0.6)"; ctx.lineWidth = 1.2 * px; ctx.setLineDash([4 * px, 3 * px]); ctx.stroke();
        ctx.setLineDash([]);
        ctx.beginPath(); ctx.arc(h.tx, h.ty, 6.5 * px, 0, 2 * Math.PI);
        ctx.fillStyle = h === S.dragHandle ? "#2a6fdb" : "rgba(42,111,219,0.85)"; ctx.fill();
        ctx.strokeStyle = "#ffffff"; ctx.lineWidth = 2 * px; ctx.stroke();
      });
    }
    p.legend.hidden = !heat;
    if (S.syncDraw) ctx.getImageData(0, 0, 1, 1);  // benchmarks: wait for the raster
    p.stats = stats;
    S.drawCount += 1;
  }

  // Heat on the mesh: a small software rasteriser in device pixels, interpolating the
  // (log-scaled) value linearly over each triangle (Gouraud shading). Path filling of
  // ten thousand triangles is slow in the browser's canvas; this costs about one pass
  // over the covered pixels. Returns the number of triangles drawn.
  const HEAT_LUT32 = (() => {
    const lut = new Uint32Array(257);
    const le = new Uint8Array(new Uint32Array([1]).buffer)[0] === 1;
    const pack = (r, g, b) => (le ? ((255 << 24) | (b << 16) | (g << 8) | r) >>> 0 : ((r << 24) | (g << 16) | (b << 8) | 255) >>> 0);
    for (let i = 0; i < 256; i++) {
      const m = /rgb\((\d+),(\d+),(\d+)\)/.exec(HEAT_LUT[Math.round(i / 255 * (HEAT_BINS - 1))]);
      lut[i + 1] = pack(+m[1], +m[2], +m[3]);
    }
    lut[0] = pack(226, 228, 232);
    return lut;
  })();
  function heatLevel(u) { return u > 0 ? Math.max(0, Math.min(1, 1 + Math.log10(u) / 4)) : -1; }

  function drawHeatTriangles(ctx, p, mesh, u) {
    const sk = p.sketch, v = sk.view, k = dpr();
    const W = p.canvas.width, H = p.canvas.height;
    const V = mesh.vertices, T = mesh.triangles, n = V.length / 2;
    const X = new Float32Array(n), Y = new Float32Array(n), L = new Float32Array(n);
    for (let i = 0; i < n; i++) {
      X[i] = k * (V[2 * i] * v.scale + v.tx); Y[i] = k * (V[2 * i + 1] * v.scale + v.ty);
      L[i] = heatLevel(u[i]);
    }
    const img = ctx.createImageData(W, H);
    const buf = new Uint32Array(img.data.buffer);
    let drawn = 0;
    for (let f = 0; f < T.length; f += 3) {
      const a = T[f], b = T[f + 1], c = T[f + 2];
      const ax = X[a], ay = Y[a], bx = X[b], by = Y[b], cx = X[c], cy = Y[c];
      let x0 = Math.max(0, Math.floor(Math.min(ax, bx, cx))), x1 = Math.min(W - 1, Math.ceil(Math.max(ax, bx, cx)));
      let y0 = Math.max(0, Math.floor(Math.min(ay, by, cy))), y1 = Math.min(H - 1, Math.ceil(Math.max(ay, by, cy)));
      if (x0 > x1 || y0 > y1) continue;
      const area = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax);
      if (!(Math.abs(area) > 1e-9)) continue;
      drawn++;
      const la = L[a], lb = L[b], lc = L[c];
      const cold = la < 0 && lb < 0 && lc < 0;
      const inv = 1 / area;
      for (let y = y0; y <= y1; y++) {
        const py = y + 0.5;
        for (let x = x0; x <= x1; x++) {
          const px = x + 0.5;
          const w0 = ((bx - px) * (cy - py) - (by - py) * (cx - px)) * inv;
          const w1 = ((cx - px) * (ay - py) - (cy - py) * (ax - px)) * inv;
          const w2 = 1 - w0 - w1;
          if (w0 < -1e-6 || w1 < -1e-6 || w2 < -1e-6) continue;
          if (cold) { buf[y * W + x] = HEAT_LUT32[0]; continue; }
          const l = w0 * Math.max(la, 0) + w1 * Math.max(lb, 0) + w2 * Math.max(lc, 0);
          buf[y * W + x] = HEAT_LUT32[1 + Math.round(255 * l)];
        }
      }
    }
    // composite over what is drawn: through an offscreen canvas (putImageData would
    // overwrite the transparent pixels too)
    const off = p.offscreen || (p.offscreen = document.createElement("canvas"));
    if (off.width !== W || off.height !== H) { off.width = W; off.height = H; }
    off.getContext("2d").putImageData(img, 0, 0);
    ctx.save(); ctx.setTransform(1, 0, 0, 1, 0, 0); ctx.drawImage(off, 0, 0); ctx.restore();
    return drawn;
  }

  function drawHeatNodes(ctx, verts, u, r) {
    const paths = new Array(HEAT_BINS + 1).fill(null).map(() => new Path2D());
    for (let i = 0; i < u.length; i++) {
      const bin = heatBin(u[i]) + 1;
      const x = verts[2 * i], y = verts[2 * i + 1];
      paths[bin].moveTo(x + r, y); paths[bin].arc(x, y, r, 0, 2 * Math.PI);
    }
    // the coldest nodes are left out: the grey strokes underneath show there
    for (let bin = 2; bin <= HEAT_BINS; bin++) {
      ctx.fillStyle = HEAT_LUT[bin - 1];
      ctx.fill(paths[bin]);
    }
    return u.length;
  }

  function drawColoredStrokes(ctx, strokes, colors, width) {
    ctx.lineWidth = width;
    let k = 0;
    strokes.forEach((s) => {
      const n = s.length / 2;
      for (let i = 0; i < n; i++, k++) {
        const col = `rgb(${colors[3 * k]},${colors[3 * k + 1]},${colors[3 * k + 2]})`;
        ctx.strokeStyle = col;
        ctx.beginPath();
        if (n === 1) { ctx.arc(s[0], s[1], width, 0, 2 * Math.PI); ctx.fillStyle = col; ctx.fill(); continue; }
        const i0 = Math.max(0, i - 0.5), i1 = Math.min(n - 1, i + 0.5);
        const p0 = lerp(s, i0), p1 = lerp(s, i), p2 = lerp(s, i1);
        ctx.moveTo(p0[0], p0[1]); ctx.lineTo(p1[0], p1[1]); ctx.lineTo(p2[0], p2[1]);
        ctx.stroke();
      }
    });
  }
  function lerp(s, t) {
    const i = Math.floor(t), f = t - i, j = Math.min(i + 1, s.length / 2 - 1);
    return [s[2 * i] + f * (s[2 * j] - s[2 * i]), s[2 * i + 1] + f * (s[2 * j + 1] - s[2 * i + 1])];
  }

  // ------------------------------------------------------------------ pointer
  function attachPointer(p) {
    const c = p.canvas, sk = p.sketch;
    let down = null;
    c.addEventListener("pointerdown", (e) => {
      try { c.setPointerCapture(e.pointerId); } catch (err) { /* synthetic events */ }
      const r = c.getBoundingClientRect();
      const sx = e.clientX - r.left, sy = e.clientY - r.top;
      down = { sx, sy, moved: false, view: Object.assign({}, sk.view), handle: null };
      if (S.opts.mode === "deform" && p.kind === "shape") {
        const h = nearestHandle(sk, sx, sy);
        if (h) { down.handle = h; S.dragHandle = h; }
      }
    });
    c.addEventListener("pointermove", (e) => {
      if (!down) return;
      const r = c.getBoundingClientRect();
      const sx = e.clientX - r.left, sy = e.clientY - r.top;
      if (Math.hypot(sx - down.sx, sy - down.sy) > 3) down.moved = true;
      if (!down.moved) return;
      if (down.handle) {
        const [x, y] = toWorld(sk, sx, sy);
        down.handle.tx = x; down.handle.ty = y;
        drawSketch(sk);
        requestArap(sk);
      } else {
        sk.view.tx = down.view.tx + (sx - down.sx);
        sk.view.ty = down.view.ty + (sy - down.sy);
        drawSketch(sk);
      }
    });
    const up = (e) => {
      if (!down) return;
      const d = down; down = null;
      S.dragHandle = null;
      const r = c.getBoundingClientRect();
      const sx = e.clientX - r.left, sy = e.clientY - r.top;
      if (d.handle) {
        if (!d.moved && e.shiftKey) { sk.handles = sk.handles.filter((h) => h !== d.handle); if (sk.handles.length) requestArap(sk); else { sk.deformed = null; } }
        else if (d.moved) requestArap(sk, true);
        drawSketch(sk);
        return;
      }
      if (d.moved || e.type === "pointercancel") return;
      const [x, y] = toWorld(sk, sx, sy);
      if (S.opts.mode === "heat") requestHeat(sk, [x, y]);
      else if (p.kind === "shape") addHandle(sk, x, y);
    };
    c.addEventListener("pointerup", up);
    c.addEventListener("pointercancel", up);
    c.addEventListener("wheel", (e) => {
      e.preventDefault();
      const r = c.getBoundingClientRect();
      const sx = e.clientX - r.left, sy = e.clientY - r.top;
      const f = Math.exp(-e.deltaY * (e.deltaMode === 1 ? 0.05 : 0.0015));
      const v = sk.view;
      v.tx = sx - f * (sx - v.tx); v.ty = sy - f * (sy - v.ty); v.scale *= f;
      drawSketch(sk);
    }, { passive: false });
  }

  function nearestHandle(sk, sx, sy) {
    let best = null, bd = 10;
    sk.handles.forEach((h) => {
      const [hx, hy] = toScreen(sk, h.tx, h.ty);
      const d = Math.hypot(hx - sx, hy - sy);
      if (d < bd) { bd = d; best = h; }
    });
    return best;
  }

  function addHandle(sk, x, y) {
    // a new handle is placed on the current (possibly deformed) pose: its rest point is
    // where that pose came from, so the deformation continues from what is shown
    if (!sk.shape) return;
    let rx = x, ry = y;
    if (sk.deformed && sk.handles.length) {
      // nearest deformed stroke sample -> its rest position
      let bd = Infinity;
      sk.deformed.strokes.forEach((s, i) => {
        for (let j = 0; j < s.length; j += 2) {
          const d = (s[j] - x) ** 2 + (s[j + 1] - y) ** 2;
          if (d < bd) { bd = d; rx = sk.strokes[i][j]; ry = sk.strokes[i][j + 1]; }
        }
      });
      sk.handles.push({ x: rx, y: ry, tx: x, ty: y });
      requestArap(sk);
    } else {
      sk.handles.push({ x: rx, y: ry, tx: x, ty: y });
    }
    drawSketch(sk);
  }

  // ------------------------------------------------------------------ controls
  function bindControls() {
    const redraw = () => drawAll();
    $("#opt-gaps").addEventListener("change", (e) => { S.opts.gaps = e.target.checked; redraw(); });
    $("#opt-holes").addEventListener("change", (e) => { S.opts.holes = e.target.checked; redraw(); });
    $("#opt-pieces").addEventListener("change", (e) => { S.opts.pieces = e.target.checked; redraw(); });
    $("#opt-strokes").addEventListener("change", (e) => { S.opts.strokes = e.target.checked; redraw(); });
    $("#opt-corr").addEventListener("change", (e) => { S.opts.corr = e.target.checked; redraw(); });
    $("#opt-baseline").addEventListener("change", (e) => {
      S.opts.baseline = e.target.checked;
      buildPanels();
      S.sketches.forEach((sk) => { if (sk.heatSource) requestHeat(sk, sk.heatSource); });
    });
    $("#btn-fit").addEventListener("click", () => { S.sketches.forEach(fitView); drawAll(); });
    $("#btn-clear-heat").addEventListener("click", () => { S.sketches.forEach((sk) => { sk.heat = {}; sk.heatSource = null; }); drawAll(); });
    $("#btn-reset-deform").addEventListener("click", () => { S.sketches.forEach((sk) => { sk.handles = []; sk.deformed = null; }); drawAll(); });
    $("#btn-fmap").addEventListener("click", () => requestFmap(false));
    $("#btn-fmap-search").addEventListener("click", () => requestFmap(true));
    document.querySelectorAll("input[name=mode]").forEach((r) => r.addEventListener("change", () => {
      S.opts.mode = document.querySelector("input[name=mode]:checked").value;
      document.body.classList.toggle("mode-deform", S.opts.mode === "deform");
      document.body.classList.toggle("mode-heat", S.opts.mode === "heat");
      $("#heat-controls").hidden = S.opts.mode !== "heat";
      $("#deform-controls").hidden = S.opts.mode !== "deform";
    }));
    const ht = $("#heat-time");
    const setFrac = () => { S.heatFrac = 0.01 * Math.pow(50, ht.value / 1000); showHeatTime(); };
    ht.value = Math.round(1000 * Math.log(S.heatFrac / 0.01) / Math.log(50));
    setFrac();
    ht.addEventListener("input", setFrac);
    ht.addEventListener("change", () => { setFrac(); S.sketches.forEach((sk) => { if (sk.heatSource) requestHeat(sk, sk.heatSource); }); });
    window.addEventListener("resize", resizeAll);
  }

  // ------------------------------------------------------------------ start
  async function start() {
    document.body.classList.add("mode-heat");
    let info;
    try { info = await api("/api/info"); } catch (e) { status("failed to load the sketches"); return; }
    $("#version").textContent = "v" + info.version;
    S.nSketches = info.sketches.length;
    S.sketches = info.sketches.map(initSketch);
    $("#fmap-controls").hidden = S.sketches.length < 2;
    bindControls();
    buildPanels();
    status("computing the shapes…");
    S.sketches.forEach((sk) => requestShape(sk, true));
    S.ready = true;
  }
  start();
})();
