// gaitbo dashboard and report: renders a snapshot (see docs/dashboard.md) as cards, SVG charts
// and a table. No library and nothing fetched from elsewhere: the live page reads
// /snapshot.json and /events from the server that sent it; the report carries its snapshot in
// a <script type="application/json" id="gaitbo-snapshot"> element.
(function () {
  "use strict";
  var SVGNS = "http://www.w3.org/2000/svg";
  var clipCounter = 0;

  // ------------------------------------------------------------------ helpers
  function el(tag, attrs, children) {
    var e = document.createElement(tag);
    setAttrs(e, attrs);
    append(e, children);
    return e;
  }
  function sv(tag, attrs, parent) {
    var e = document.createElementNS(SVGNS, tag);
    setAttrs(e, attrs);
    if (parent) parent.appendChild(e);
    return e;
  }
  function setAttrs(e, attrs) {
    if (!attrs) return;
    Object.keys(attrs).forEach(function (k) {
      var v = attrs[k];
      if (v === null || v === undefined) return;
      if (k === "text") e.textContent = String(v);
      else e.setAttribute(k, String(v));
    });
  }
  function append(e, children) {
    if (children === null || children === undefined) return;
    if (!Array.isArray(children)) children = [children];
    children.forEach(function (c) {
      if (c === null || c === undefined) return;
      e.appendChild(typeof c === "string" ? document.createTextNode(c) : c);
    });
  }
  function finite(v) {
    return typeof v === "number" && isFinite(v);
  }
  // Numbers for people: 4 significant digits, exponent only when needed.
  function fmt(v, digits) {
    if (!finite(v)) return "\u2013";
    var a = Math.abs(v);
    if (a !== 0 && (a >= 1e5 || a < 1e-3)) return v.toExponential((digits || 4) - 1);
    return String(Number(v.toPrecision(digits || 4)));
  }
  function unitText(u) {
    return u ? " " + u : "";
  }
  function timeText(iso) {
    if (!iso) return "\u2013";
    var d = new Date(iso);
    if (isNaN(d.getTime())) return String(iso);
    return d.toLocaleString(undefined, {
      year: "numeric", month: "2-digit", day: "2-digit",
      hour: "2-digit", minute: "2-digit", second: "2-digit",
    });
  }
  function niceTicks(lo, hi, n) {
    if (!(hi > lo)) { hi = lo + 1; lo = lo - 1; }
    var raw = (hi - lo) / Math.max(1, n);
    var mag = Math.pow(10, Math.floor(Math.log10(raw)));
    var step = [1, 2, 2.5, 5, 10].map(function (m) { return m * mag; })
      .filter(function (s) { return s >= raw; })[0] || 10 * mag;
    var out = [];
    for (var t = Math.ceil(lo / step) * step; t <= hi + step * 1e-9; t += step) {
      out.push(Math.abs(t) < step * 1e-9 ? 0 : t);
    }
    return out;
  }
  function extent(values, pad) {
    var v = values.filter(finite);
    if (!v.length) return [0, 1];
    var lo = Math.min.apply(null, v), hi = Math.max.apply(null, v);
    if (hi === lo) { var w = Math.abs(lo) * 0.1 || 1; return [lo - w, hi + w]; }
    var p = (hi - lo) * (pad === undefined ? 0.06 : pad);
    return [lo - p, hi + p];
  }
  // Data range of measured values widened by band ends, each clipped to a quarter of the
  // values' span beyond them: a band that is huge far from the data (a model fitted on one or
  // two trials) runs off the chart instead of flattening it.
  function valueDomain(values, bandEnds) {
    var v = values.filter(finite);
    if (!v.length) return extent(bandEnds);
    var lo = Math.min.apply(null, v), hi = Math.max.apply(null, v);
    var span = 0.25 * (hi - lo || Math.abs(hi) * 0.2 || 1);
    var ends = bandEnds.filter(finite).map(function (b) {
      return Math.min(hi + span, Math.max(lo - span, b));
    });
    return extent(v.concat(ends));
  }

  // ------------------------------------------------------------------ charts
  // spec: {width, height, xdomain, ydomain, xlabel, ylabel, layers: [...], integerX}
  // layer kinds: band (x, lo, hi), line (x, y, step, data), points (x, y, shape, titles),
  // bars (x, lo, hi), vline (x), hline (y), rug (x). Each has a css class `cls`. A line with
  // `data: true` carries the values it draws as data-x/data-y attributes (for scripts, tests).
  // spec.margin overrides parts of the margins, spec.yticks the number of y ticks.
  function chart(spec) {
    var W = spec.width || 720, H = spec.height || 300;
    var m = { l: 64, r: 14, t: 12, b: 44 };
    Object.keys(spec.margin || {}).forEach(function (k) { m[k] = spec.margin[k]; });
    var x0 = spec.xdomain[0], x1 = spec.xdomain[1], y0 = spec.ydomain[0], y1 = spec.ydomain[1];
    function X(v) { return m.l + (v - x0) / (x1 - x0 || 1) * (W - m.l - m.r); }
    function Y(v) { return H - m.b - (v - y0) / (y1 - y0 || 1) * (H - m.t - m.b); }
    var svg = sv("svg", { class: "chart", viewBox: "0 0 " + W + " " + H, role: "img" });
    if (spec.title) sv("title", { text: spec.title }, svg);
    var clipId = "gaitbo-clip-" + (++clipCounter);
    var defs = sv("defs", null, svg);
    var cp = sv("clipPath", { id: clipId }, defs);
    sv("rect", { x: m.l, y: m.t, width: W - m.l - m.r, height: H - m.t - m.b }, cp);
    var grid = sv("g", { class: "grid" }, svg);
    var axis = sv("g", { class: "axis" }, svg);
    var xt = niceTicks(x0, x1, spec.xticks || 8).filter(function (t) {
      return !spec.integerX || Math.abs(t - Math.round(t)) < 1e-9;
    });
    var yt = niceTicks(y0, y1, spec.yticks || 5);
    xt.forEach(function (t) {
      if (t < x0 || t > x1) return;
      sv("line", { x1: X(t), x2: X(t), y1: m.t, y2: H - m.b }, grid);
      sv("line", { x1: X(t), x2: X(t), y1: H - m.b, y2: H - m.b + 4 }, axis);
      sv("text", { x: X(t), y: H - m.b + 16, "text-anchor": "middle", text: fmt(t, 6) }, axis);
    });
    yt.forEach(function (t) {
      if (t < y0 || t > y1) return;
      sv("line", { x1: m.l, x2: W - m.r, y1: Y(t), y2: Y(t) }, grid);
      sv("line", { x1: m.l - 4, x2: m.l, y1: Y(t), y2: Y(t) }, axis);
      sv("text", { x: m.l - 7, y: Y(t) + 4, "text-anchor": "end", text: fmt(t, 6) }, axis);
    });
    sv("path", { d: "M" + m.l + "," + m.t + "V" + (H - m.b) + "H" + (W - m.r), fill: "none" }, axis);
    if (spec.xlabel) {
      sv("text", { class: "label", x: (m.l + W - m.r) / 2, y: H - 8, "text-anchor": "middle", text: spec.xlabel }, svg);
    }
    if (spec.ylabel) {
      sv("text", {
        class: "label", x: -(m.t + H - m.b) / 2, y: 15, transform: "rotate(-90)",
        "text-anchor": "middle", text: spec.ylabel,
      }, svg);
    }
    var plot = sv("g", { "clip-path": "url(#" + clipId + ")" }, svg);
    var edge = sv("g", null, svg); // markers on the axes' edge (clipped values)
    (spec.layers || []).forEach(function (L) {
      var i;
      if (L.kind === "band") {
        var top = [], bot = [];
        for (i = 0; i < L.x.length; i++) {
          if (finite(L.lo[i]) && finite(L.hi[i])) {
            top.push(X(L.x[i]) + "," + Y(L.hi[i]));
            bot.unshift(X(L.x[i]) + "," + Y(L.lo[i]));
          }
        }
        if (top.length) sv("polygon", { class: L.cls, points: top.concat(bot).join(" ") }, plot);
      } else if (L.kind === "line") {
        var d = "", pen = false;
        for (i = 0; i < L.x.length; i++) {
          if (!finite(L.y[i])) { pen = false; continue; }
          if (!pen) { d += "M" + X(L.x[i]) + "," + Y(L.y[i]); pen = true; continue; }
          if (L.step) d += "H" + X(L.x[i]);
          d += "L" + X(L.x[i]) + "," + Y(L.y[i]);
        }
        if (d) {
          var path = sv("path", { class: L.cls, d: d }, plot);
          if (L.data) {
            path.setAttribute("data-x", L.x.join(" "));
            path.setAttribute("data-y", L.y.map(function (v) { return finite(v) ? v : "null"; }).join(" "));
          }
        }
      } else if (L.kind === "bars") {
        for (i = 0; i < L.x.length; i++) {
          if (!finite(L.lo[i]) || !finite(L.hi[i])) continue;
          sv("line", { class: L.cls, x1: X(L.x[i]), x2: X(L.x[i]), y1: Y(L.lo[i]), y2: Y(L.hi[i]) }, plot);
        }
      } else if (L.kind === "points") {
        for (i = 0; i < L.x.length; i++) {
          var yv = L.y[i], px = X(L.x[i]);
          if (!finite(yv)) continue;
          var clipped = yv > y1 ? "up" : yv < y0 ? "down" : null;
          var py = Y(Math.min(y1, Math.max(y0, yv)));
          var g = sv("g", { class: "pt" }, clipped ? edge : plot);
          if (L.titles) sv("title", { text: L.titles[i] }, g);
          if (clipped) {
            var s = clipped === "up" ? -1 : 1;
            sv("path", { class: L.cls, d: "M" + px + "," + py + "l-4," + (-6 * s) + "h8z" }, g);
          } else if (L.shape === "cross") {
            sv("path", { class: L.cls, d: "M" + (px - 4) + "," + (py - 4) + "l8,8M" + (px - 4) + "," + (py + 4) + "l8,-8" }, g);
          } else {
            sv("circle", { class: L.cls, cx: px, cy: py, r: L.r || 3.6 }, g);
          }
        }
      } else if (L.kind === "hline") {
        if (finite(L.y)) sv("line", { class: L.cls, x1: m.l, x2: W - m.r, y1: Y(L.y), y2: Y(L.y) }, plot);
      } else if (L.kind === "vline") {
        if (finite(L.x)) sv("line", { class: L.cls, x1: X(L.x), x2: X(L.x), y1: m.t, y2: H - m.b }, plot);
      } else if (L.kind === "rug") {
        for (i = 0; i < L.x.length; i++) {
          if (!finite(L.x[i])) continue;
          sv("line", { class: L.cls, x1: X(L.x[i]), x2: X(L.x[i]), y1: H - m.b, y2: H - m.b - 7 }, plot);
        }
      }
    });
    return svg;
  }

  // A legend item: a little swatch drawn with the same css class as the layer.
  function legend(items) {
    var ul = el("ul", { class: "legend" });
    items.forEach(function (it) {
      var s = sv("svg", { width: 22, height: 12, viewBox: "0 0 22 12" });
      if (it.kind === "band") sv("rect", { class: it.cls, x: 1, y: 2, width: 20, height: 8 }, s);
      else if (it.kind === "bar") sv("line", { class: it.cls, x1: 11, x2: 11, y1: 0, y2: 12 }, s);
      else if (it.kind === "point") sv("circle", { class: it.cls, cx: 11, cy: 6, r: 3.6 }, s);
      else if (it.kind === "cross") sv("path", { class: it.cls, d: "M7,2l8,8M7,10l8,-8" }, s);
      else sv("line", { class: it.cls, x1: 1, x2: 21, y1: 6, y2: 6 }, s);
      ul.appendChild(el("li", null, [s, it.label]));
    });
    return ul;
  }

  function paramTable(params, x) {
    var t = el("table", { class: "params" });
    params.forEach(function (p, i) {
      t.appendChild(el("tr", null, [
        el("td", { text: p.name }),
        el("td", { class: "n", text: fmt(x[i], 5) }),
        el("td", { text: p.unit || "" }),
      ]));
    });
    return t;
  }

  // ------------------------------------------------------------------ panels
  // Each panel: {id, title, show(snapshot) -> bool, render(snapshot, container)}. A new view
  // (e.g. the probability of a fall along the slices, once the journal records it) is one more
  // entry here, drawn from one more key of the snapshot.
  var PANELS = [
    { id: "trace", title: "Value per trial", show: function (s) { return s.trials.length > 0; }, render: renderTrace },
    { id: "slices", title: "Model slices through the recommendation", show: function (s) { return s.slices.length > 0; }, render: renderSlices },
    { id: "animation", title: "Recommended gait, simulated", show: function (s) { return !!s.animation; }, render: renderAnimation },
  ];

  function objectiveLabel(s) {
    var o = s.objective;
    return o.name + (o.unit ? " [" + o.unit + "]" : "");
  }

  function renderTrace(s, box) {
    var tr = s.trials, ids = tr.map(function (t) { return t.id; });
    var vals = tr.map(function (t) { return t.value; });
    var ends = [];
    tr.forEach(function (t) { if (t.prediction) ends.push(t.prediction.lo, t.prediction.hi); });
    s.pending.forEach(function (p) { if (p.prediction) ends.push(p.prediction.lo, p.prediction.hi); });
    var ydom = valueDomain(vals, ends);
    var failY = ydom[0] + 0.03 * (ydom[1] - ydom[0]);
    function pick(f) { return tr.filter(f); }
    var inside = pick(function (t) { return t.value !== null && t.inside !== false; });
    var outside = pick(function (t) { return t.value !== null && t.inside === false; });
    var failed = pick(function (t) { return t.status === "failed"; });
    var withPred = pick(function (t) { return t.status !== "pending" && t.prediction; });
    var pend = s.pending.filter(function (p) { return p.prediction; });
    function title(t) {
      var p = t.prediction;
      return "trial " + t.id + ": " + fmt(t.value) + unitText(s.objective.unit) +
        (p ? " (predicted " + fmt(p.lo) + " to " + fmt(p.hi) + ")" : "");
    }
    var layers = [
      { kind: "bars", cls: "s-predbar", x: withPred.map(function (t) { return t.id; }),
        lo: withPred.map(function (t) { return t.prediction.lo; }), hi: withPred.map(function (t) { return t.prediction.hi; }) },
      { kind: "bars", cls: "s-pendbar", x: pend.map(function (p) { return p.id; }),
        lo: pend.map(function (p) { return p.prediction.lo; }), hi: pend.map(function (p) { return p.prediction.hi; }) },
      { kind: "line", cls: "s-best", step: true, x: ids, y: tr.map(function (t) { return t.best_so_far; }) },
      { kind: "points", cls: "s-obs", x: inside.map(function (t) { return t.id; }), y: inside.map(function (t) { return t.value; }), titles: inside.map(title) },
      { kind: "points", cls: "s-out", x: outside.map(function (t) { return t.id; }), y: outside.map(function (t) { return t.value; }), titles: outside.map(title) },
      { kind: "points", cls: "s-fail", shape: "cross", x: failed.map(function (t) { return t.id; }), y: failed.map(function () { return failY; }),
        titles: failed.map(function (t) { return "trial " + t.id + ": failed" + (t.reason ? " (" + t.reason + ")" : ""); }) },
    ];
    var xd = [Math.min.apply(null, ids) - 0.7, Math.max.apply(null, ids) + 0.7];
    box.appendChild(chart({
      width: 960, height: 320, xdomain: xd, ydomain: ydom, integerX: true,
      xlabel: "trial", ylabel: objectiveLabel(s), layers: layers,
      title: "measured value of every trial with the interval the model predicted for it",
    }));
    var c = s.calibration, items = [
      { kind: "point", cls: "s-obs", label: "measured value" + (c.n ? " (inside its predicted interval)" : "") },
    ];
    if (c.n) {
      items.push({ kind: "point", cls: "s-out", label: "outside its predicted interval: " + (c.n - c.inside) + " of " + c.n +
        (c.without_prediction > 1 ? " (" + c.without_prediction + " trials without a prediction)" : "") });
      items.push({ kind: "bar", cls: "s-predbar", label: "model's 95% predictive interval of the measurement (noise included), made before the trial" });
    }
    if (failed.length) items.push({ kind: "cross", cls: "s-fail", label: "failed trial (no value)" });
    if (pend.length) items.push({ kind: "bar", cls: "s-pendbar", label: "pending trial: predicted interval" });
    items.push({ kind: "line", cls: "s-best", label: "best so far (" + s.objective.direction + ")" });
    box.appendChild(legend(items));
  }

  function renderSlices(s, box) {
    var fm = s.fall_model;
    var all = [], vals = [];
    s.slices.forEach(function (sl) { all = all.concat(sl.lo, sl.hi); vals = vals.concat(sl.mean); });
    var ydom = valueDomain(vals.concat(all), []);
    var grid = el("div", { class: "slices" });
    s.slices.forEach(function (sl) {
      var cell = el("div", { class: "slice", "data-parameter": sl.name });
      var xd = [sl.x[0], sl.x[sl.x.length - 1]];
      cell.appendChild(chart({
        width: 360, height: 230, xdomain: xd, ydomain: ydom, xticks: 5,
        xlabel: sl.name + (sl.unit ? " [" + sl.unit + "]" : ""), ylabel: s.objective.name,
        title: "model along " + sl.name + ", the other parameters at the recommendation",
        layers: [
          { kind: "band", cls: "s-band", x: sl.x, lo: sl.lo, hi: sl.hi },
          { kind: "line", cls: "s-predline", x: sl.x, y: sl.lo_measurement },
          { kind: "line", cls: "s-predline", x: sl.x, y: sl.hi_measurement },
          { kind: "line", cls: "s-mean", x: sl.x, y: sl.mean },
          { kind: "vline", cls: "s-rec", x: sl.at },
          { kind: "rug", cls: "s-rug", x: sl.evaluated },
        ],
      }));
      if (fm && sl.p_fall) cell.appendChild(fallChart(s, sl));
      grid.appendChild(cell);
    });
    box.appendChild(grid);
    var items = [
      { kind: "line", cls: "s-mean", label: "model's mean value" },
      { kind: "band", cls: "s-band", label: "model's 95% band of the mean value (no measurement noise)" },
      { kind: "line", cls: "s-predline", label: "95% predictive interval of a measurement (noise included)" },
      { kind: "line", cls: "s-rec", label: "recommendation" },
      { kind: "bar", cls: "s-rug", label: "values evaluated (at other settings of the other parameters)" },
    ];
    if (fm) {
      items.push({ kind: "line", cls: "s-pfall", label: "P(fall) per run, the fall model's estimate" });
      items.push({ kind: "point", cls: "s-pfall-rec", label: "P(fall) per run of the recommendation" });
      if (finite(fm.recommend_fall_risk)) {
        items.push({ kind: "line", cls: "s-risk", label: "risk limit of the recommendation (" + fmt(fm.recommend_fall_risk) + ")" });
      }
    }
    box.appendChild(legend(items));
    box.appendChild(el("p", { class: "note", text:
      "Each panel varies one parameter and holds the others at the recommended gait (the evaluated " +
      "point of lowest posterior mean); the ticks at the bottom show where that parameter was evaluated." +
      (fm ? " Under each, the fall model's probability that one run of that gait falls (" + fm.kind +
        ", fitted on the falls of " + fm.trials + " trials: " + fm.falls + " of " + fm.runs + " runs fell)." : "") }));
  }

  // P(fall) per run along one slice: its own 0..1 axis under the slice's objective chart.
  function fallChart(s, sl) {
    var fm = s.fall_model, r = s.recommendation;
    var pr = r && finite(r.p_fall) ? r.p_fall : null;
    var svg = chart({
      width: 360, height: 150, xdomain: [sl.x[0], sl.x[sl.x.length - 1]], ydomain: [0, 1],
      xticks: 5, yticks: 2, xlabel: sl.name + (sl.unit ? " [" + sl.unit + "]" : ""), ylabel: "P(fall) per run",
      title: "fall model's P(fall) per run along " + sl.name + ", the other parameters at the recommendation",
      layers: [
        { kind: "hline", cls: "s-risk", y: fm.recommend_fall_risk },
        { kind: "vline", cls: "s-rec", x: sl.at },
        { kind: "line", cls: "s-pfall", x: sl.x, y: sl.p_fall, data: true },
        { kind: "rug", cls: "s-rug", x: sl.evaluated },
        { kind: "points", cls: "s-pfall-rec", r: 4.5, x: pr === null ? [] : [sl.at], y: pr === null ? [] : [pr],
          titles: ["P(fall) per run at the recommendation: " + fmt(pr, 3)] },
      ],
    });
    svg.setAttribute("class", "chart p-fall");
    svg.setAttribute("data-parameter", sl.name);
    svg.setAttribute("data-at", String(sl.at));
    if (pr !== null) svg.setAttribute("data-p-fall-at", String(pr));
    return svg;
  }

  var animTimer = null;
  function renderAnimation(s, box) {
    var a = s.animation, W = 720, H = 250, scale = 330, window_m = W / scale;
    var svg = sv("svg", { class: "chart", viewBox: "0 0 " + W + " " + H, role: "img" });
    sv("title", { text: "stick figure of the recommended gait" }, svg);
    var ground = sv("g", null, svg);
    var trunk = sv("rect", { class: "s-trunk", width: 0.1 * scale, height: 0.12 * scale }, svg);
    var legs = [0, 1].map(function (k) { return sv("polyline", { class: "s-leg" + k }, svg); });
    var feet = [0, 1].map(function (k) { return sv("circle", { class: "s-foot" + k, r: 6 }, svg); });
    var label = sv("text", { x: 10, y: 18, text: "" }, svg);
    var gy = H - 24;
    function px(x, hx) { return W / 2 + (x - hx) * scale; }
    function py(y) { return gy - y * scale; }
    var frame = 0;
    function draw() {
      if (!document.body.contains(svg)) { clearInterval(animTimer); return; }
      var i = frame % a.t.length, hip = a.hip[i];
      while (ground.firstChild) ground.removeChild(ground.firstChild);
      sv("line", { class: "s-ground", x1: 0, x2: W, y1: gy, y2: gy }, ground);
      var first = Math.floor((hip[0] - window_m / 2) * 10) / 10;
      for (var xm = first; xm < hip[0] + window_m / 2; xm += 0.1) {
        sv("line", { class: "s-hatch", x1: px(xm, hip[0]), x2: px(xm, hip[0]) - 7, y1: gy, y2: gy + 7 }, ground);
      }
      setAttrs(trunk, { x: px(hip[0] - 0.05, hip[0]), y: py(hip[1] + 0.12) });
      [1, 0].forEach(function (k) {
        var kn = a.knees[i][k], ft = a.feet[i][k];
        setAttrs(legs[k], { points: [px(hip[0], hip[0]), py(hip[1]), px(kn[0], hip[0]), py(kn[1]), px(ft[0], hip[0]), py(ft[1])].join(",") });
        setAttrs(feet[k], { cx: px(ft[0], hip[0]), cy: py(ft[1]), fill: a.contacts[i][k] ? (k ? "#ff7f0e" : "#1f77b4") : "#fff" });
      });
      label.textContent = "t = " + a.t[i].toFixed(2) + " s   x = " + hip[0].toFixed(2) + " m";
      frame += 1;
    }
    draw();
    if (animTimer) clearInterval(animTimer);
    animTimer = setInterval(draw, 1000 / a.fps);
    box.appendChild(svg);
    box.appendChild(el("p", { class: "note", text:
      "The recommended gait walking " + a.duration + " s in the simulator (noise seed " + a.seed + "): " +
      fmt(a.speed, 3) + " m/s" + (a.fell ? ", fell at " + fmt(a.fall_time, 3) + " s" : ", no fall") +
      ". Left leg blue, right leg orange; a filled foot is on the ground." }));
  }

  // ------------------------------------------------------------------ cards and table
  function renderCards(s) {
    var o = s.objective, u = unitText(o.unit);
    var best = document.getElementById("card-best");
    best.replaceChildren(el("h2", { text: "Best measured" }));
    if (s.best) {
      var bt = s.trials.filter(function (t) { return t.id === s.best.trial; })[0];
      best.appendChild(el("div", { class: "big", id: "best-value", "data-value": String(s.best.value), text: fmt(s.best.value) + u }));
      best.appendChild(el("div", { class: "sub", text: "trial " + s.best.trial + " (" + o.direction + ")" }));
      if (bt) best.appendChild(paramTable(s.parameters, bt.x));
    } else {
      best.appendChild(el("div", { class: "sub", id: "best-value", text: "no finished trial yet" }));
    }
    var rec = document.getElementById("card-rec");
    rec.replaceChildren(el("h2", { text: "Recommendation" }));
    var r = s.recommendation;
    if (r) {
      rec.appendChild(el("div", { class: "big", id: "rec-value", "data-value": String(r.mean), text: fmt(r.mean) + u }));
      rec.appendChild(el("div", { class: "sub", text:
        "model's mean value; 95% band " + fmt(r.lo) + " to " + fmt(r.hi) + u +
        "; one measurement there: " + fmt(r.lo_measurement) + " to " + fmt(r.hi_measurement) + u }));
      if (s.fall_model && finite(r.p_fall)) {
        rec.appendChild(el("div", { class: "sub" }, [
          "P(fall) per run: ",
          el("span", { id: "rec-p-fall", "data-value": String(r.p_fall), text: fmt(r.p_fall, 3) }),
          " (the fall model's estimate" + (finite(s.fall_model.recommend_fall_risk) && r.p_fall > s.fall_model.recommend_fall_risk
            ? "; above the risk limit " + fmt(s.fall_model.recommend_fall_risk) + ": no evaluated gait meets it yet)" : ")"),
        ]));
      }
      rec.appendChild(el("div", { class: "sub", text: r.trial !== null ?
        "trial " + r.trial + ": the evaluated point with the best posterior mean" : "a prior-data point" }));
      rec.appendChild(paramTable(s.parameters, r.x));
    } else {
      rec.appendChild(el("div", { class: "sub", text: "no model yet (no finished trial)" }));
    }
    var nx = document.getElementById("card-next");
    nx.replaceChildren(el("h2", { text: "Next (pending)" }));
    if (s.pending.length) {
      s.pending.forEach(function (p) {
        var pr = p.prediction;
        nx.appendChild(el("div", { class: "sub", text:
          "trial " + p.id + " (" + p.source + "), handed out " + timeText(p.asked) +
          (p.measurements ? ", " + p.measurements + " run(s) recorded" : "") +
          (pr ? "; predicted " + fmt(pr.lo) + " to " + fmt(pr.hi) + u : "") }));
        nx.appendChild(paramTable(s.parameters, p.x));
      });
    } else {
      nx.appendChild(el("div", { class: "sub", text: "no trial pending" }));
      if (s.lab) {
        nx.appendChild(el("p", { class: "note" }, ["the next one: ", el("code", { text: "gaitbo suggest --journal " + s.journal })]));
      }
    }
  }

  // Falls of a trial as "k/m" (k of m runs fell) when the count of runs is known.
  function fallsText(t) {
    if (t.falls_reported) return t.falls_reported[0] + "/" + t.falls_reported[1];
    if (t.falls === null || t.falls === undefined) return "\u2013";
    return t.runs !== null && t.runs !== undefined ? t.falls + "/" + t.runs : String(t.falls);
  }

  function renderTable(s) {
    var table = document.getElementById("trials");
    var u = s.objective.unit;
    var head = ["trial", "source", "status", s.objective.name + (u ? " [" + u + "]" : ""),
      "predicted 95%", "runs", "falls", "time (s)", "finished at"];
    s.parameters.forEach(function (p) { head.push(p.name + (p.unit ? " [" + p.unit + "]" : "")); });
    var thead = el("thead", null, el("tr", null, head.map(function (h, i) {
      return el("th", { class: i === 1 || i === 2 || i === 8 ? "l" : null, text: h });
    })));
    var tbody = el("tbody");
    s.trials.slice().reverse().forEach(function (t) {
      var p = t.prediction;
      var cls = t.status + (s.best && s.best.trial === t.id ? " best" : "");
      var status = (t.status === "failed" || t.status === "retracted") && t.reason ? t.status + ": " + t.reason : t.status;
      if (t.status === "pending" && t.measurements) status += " (" + t.measurements + " runs)";
      var cells = [
        el("td", { text: String(t.id) }),
        el("td", { class: "l", text: t.source }),
        el("td", { class: "l status", text: status }),
        el("td", { class: "value" + (t.inside === false ? " outside" : ""), "data-value": t.value === null ? "" : String(t.value), text: fmt(t.value) }),
        el("td", { text: p ? fmt(p.lo) + " to " + fmt(p.hi) : "\u2013" }),
        el("td", { text: t.runs === null ? "\u2013" : String(t.runs) }),
        el("td", { class: "falls", text: fallsText(t) }),
        el("td", { text: fmt(t.duration, 3) }),
        el("td", { class: "l", text: timeText(t.told) }),
      ];
      t.x.forEach(function (v) { cells.push(el("td", { text: fmt(v, 5) })); });
      tbody.appendChild(el("tr", { class: cls, "data-trial-id": String(t.id), "data-status": t.status }, cells));
    });
    table.replaceChildren(thead, tbody);
  }

  function renderPanels(s) {
    var main = document.getElementById("panels");
    var kept = [];
    PANELS.forEach(function (P) {
      if (!P.show(s)) return;
      var box = el("section", { class: "panel", id: "panel-" + P.id }, el("h2", { text: P.title }));
      P.render(s, box);
      kept.push(box);
    });
    main.replaceChildren.apply(main, kept);
  }

  function renderStatus(s, live) {
    var st = document.getElementById("status");
    var dot = el("span", { class: "dot" + (live === true ? " live" : live === false ? " lost" : "") });
    var parts = s.n_trials + " trials: " + s.n_finished + " finished" +
      (s.n_failed ? " (" + s.n_failed + " failed)" : "") + ", " + s.n_pending + " pending" +
      (s.n_retracted ? ", " + s.n_retracted + " retracted" : "") +
      (s.n_prior ? "; " + s.n_prior + " prior points" : "");
    var mode = live === null ? "report of " + timeText(s.read_at) + " (does not update)"
      : live ? "live, read " + timeText(s.read_at) : "connection lost, retrying (last read " + timeText(s.read_at) + ")";
    st.replaceChildren(dot, parts + " \u00b7 " + mode);
    st.setAttribute("data-n-trials", String(s.n_trials));
  }

  function renderWarnings(s) {
    var w = document.getElementById("warnings");
    w.replaceChildren.apply(w, (s.warnings || []).map(function (t) { return el("p", { class: "warning", text: t }); }));
  }

  function renderFooter(s) {
    var f = document.getElementById("footer");
    var m = s.model;
    var txt = "journal " + s.journal + " (" + s.bytes + " bytes), started " + timeText(s.created) +
      ", gaitbo " + (s.gaitbo || "?") + ".";
    if (m) {
      txt += " Model: " + m.observations + " observations, kernel " + m.kernel + ", output transform " +
        m.output_transform + ", measurement noise std about " + fmt(m.noise_std, 3) + unitText(s.objective.unit) +
        " at the recommendation; length-scales " + m.lengthscales.map(function (v, i) {
          return s.parameters[i].name + " " + fmt(v, 3);
        }).join(", ") + ".";
    }
    f.replaceChildren(txt);
  }

  var last = null;
  function render(s, live) {
    if (!s) return;
    last = s;
    document.getElementById("title").textContent = "gaitbo: " + s.journal;
    renderStatus(s, live);
    renderWarnings(s);
    renderCards(s);
    renderPanels(s);
    renderTable(s);
    renderFooter(s);
    document.body.setAttribute("data-rendered", String(s.read_at) + "#" + s.bytes);
  }

  function start() {
    var embedded = document.getElementById("gaitbo-snapshot");
    if (embedded) {
      render(JSON.parse(embedded.textContent), null);
      return;
    }
    fetch("snapshot.json", { cache: "no-store" })
      .then(function (r) { return r.json(); })
      .then(function (s) { if (!last) render(s, true); })
      .catch(function () { /* the event stream below delivers it too */ });
    var es = new EventSource("events");
    es.addEventListener("snapshot", function (ev) { render(JSON.parse(ev.data), true); });
    es.onerror = function () { if (last) renderStatus(last, false); };
    es.onopen = function () { if (last) renderStatus(last, true); };
  }

  if (document.readyState === "loading") document.addEventListener("DOMContentLoaded", start);
  else start();
})();
