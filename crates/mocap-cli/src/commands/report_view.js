// The 3D view of a mocap-label report: markers drawn on a canvas by hand (orthographic
// projection about the vertical), sticks between markers of one segment, colour by
// confidence, a frame slider with play/pause, the label timeline linked to the frame,
// a review list that jumps to pieces, and a fix panel whose corrections download as
// JSON for `mocap-label relabel`. Text from the trial is only ever set as textContent.
(function () {
  "use strict";
  var D = JSON.parse(document.getElementById("mocap-data").textContent);
  var NP = D.points.length, NF = D.frames, STRIDE = D.stride || 1;
  var raw = atob(D.positions);
  var bytes = new Uint8Array(raw.length);
  for (var i = 0; i < raw.length; i++) bytes[i] = raw.charCodeAt(i);
  var P = new Float32Array(bytes.buffer);
  var UP = D.up, AX = [0, 1, 2].filter(function (a) { return a !== UP; });
  var canvas = document.getElementById("view");
  var ctx = canvas.getContext("2d");
  var slider = document.getElementById("frame");
  var S = {
    frame: 0, playing: false, az: -0.7, el: 0.3, zoom: 1, sel: null, hover: -1,
    names: false, fixes: [], override: {}, centre: null, drawn: 0
  };

  // Position of point p at frame f, or null.
  function pos(f, p) {
    var k = (Math.floor(f / STRIDE) * NP + p) * 3;
    var x = P[k], y = P[k + 1], z = P[k + 2];
    if (!(x === x && y === y && z === z)) return null;
    return [x, y, z];
  }
  // Index of the piece of point p that holds frame f, or -1 (binary search).
  function pieceAt(p, f) {
    var ps = D.points[p].pieces, lo = 0, hi = ps.length - 1;
    while (lo <= hi) {
      var m = (lo + hi) >> 1;
      if (f < ps[m][0]) hi = m - 1; else if (f > ps[m][1]) lo = m + 1; else return m;
    }
    return -1;
  }
  function labelOf(p, k) {
    var key = p + ":" + k;
    if (key in S.override) return S.override[key];
    return D.points[p].label;
  }
  function colour(p, k) {
    var key = p + ":" + k;
    if (key in S.override || (k >= 0 && D.points[p].pieces[k][3])) return "#7d3cc8";
    if (labelOf(p, k) === null) return "#999999";
    var c = k >= 0 ? D.points[p].pieces[k][2] : D.points[p].confidence;
    if (c === null || c === undefined) return "#4a7fb5";
    return c >= 0.9 ? "#2e8b57" : c >= 0.6 ? "#d8a31a" : "#c0392b";
  }

  // The body's height in trial units: the median over frames of the 5th-95th
  // percentile extent along the vertical (far extraneous points do not shrink the view).
  var height = (function () {
    var spans = [];
    for (var f = 0; f < NF; f += Math.max(STRIDE, Math.floor(NF / 50) || 1)) {
      var zs = [];
      for (var p = 0; p < NP; p++) {
        var v = pos(f, p);
        if (v) zs.push(v[UP]);
      }
      if (zs.length < 3) continue;
      zs.sort(function (a, b) { return a - b; });
      var lo = zs[Math.floor(zs.length * 0.05)], hi = zs[Math.ceil(zs.length * 0.95) - 1];
      if (hi > lo) spans.push((hi - lo) * 1.1);
    }
    spans.sort(function (a, b) { return a - b; });
    return spans.length ? spans[spans.length >> 1] : 1000 / D.mm_per_unit;
  })();

  // The view's centre: the median position of the labelled markers of the frame (of all
  // markers when none is labelled).
  function centreOf(f) {
    var axes = [[], [], []], any = D.points.some(function (q) { return q.label !== null; });
    for (var p = 0; p < NP; p++) {
      var v = pos(f, p);
      if (v && (!any || D.points[p].label !== null)) { axes[0].push(v[0]); axes[1].push(v[1]); axes[2].push(v[2]); }
    }
    if (!axes[0].length) return S.centre || [0, 0, 0];
    return axes.map(function (a) { a.sort(function (x, y) { return x - y; }); return a[a.length >> 1]; });
  }
  function project(v, c, W, H) {
    var s = (H * 0.8 / Math.max(height, 1e-6)) * S.zoom;
    var dx = v[AX[0]] - c[AX[0]], dy = v[AX[1]] - c[AX[1]], dz = v[UP] - c[UP];
    var ca = Math.cos(S.az), sa = Math.sin(S.az), ce = Math.cos(S.el), se = Math.sin(S.el);
    var x = ca * dx - sa * dy, y = sa * dx + ca * dy;
    return [W / 2 + x * s, H / 2 - (dz * ce - y * se) * s, y * ce + dz * se];
  }

  var screen = [];
  function draw() {
    var W = canvas.width, H = canvas.height, f = S.frame;
    S.centre = centreOf(f);
    ctx.fillStyle = "#fbfbfb";
    ctx.fillRect(0, 0, W, H);
    // Floor line under the body and the vertical's direction.
    screen = [];
    for (var p = 0; p < NP; p++) {
      var v = pos(f, p);
      screen.push(v ? project(v, S.centre, W, H) : null);
    }
    ctx.strokeStyle = "#b9b9b9";
    ctx.lineWidth = 1.5;
    ctx.beginPath();
    for (var s = 0; s < D.sticks.length; s++) {
      var a = screen[D.sticks[s][0]], b = screen[D.sticks[s][1]];
      if (a && b) { ctx.moveTo(a[0], a[1]); ctx.lineTo(b[0], b[1]); }
    }
    ctx.stroke();
    var order = [];
    for (p = 0; p < NP; p++) if (screen[p]) order.push(p);
    order.sort(function (a, b) { return screen[b][2] - screen[a][2]; });
    ctx.font = "11px system-ui, sans-serif";
    var drawn = 0;
    for (var i = 0; i < order.length; i++) {
      p = order[i];
      var q = screen[p], k = pieceAt(p, f);
      ctx.fillStyle = colour(p, k);
      ctx.beginPath();
      ctx.arc(q[0], q[1], 4.5, 0, 2 * Math.PI);
      ctx.fill();
      drawn++;
      var selected = S.sel && S.sel.point === p && S.sel.piece === k;
      if (selected) {
        ctx.strokeStyle = "#000";
        ctx.lineWidth = 2;
        ctx.beginPath();
        ctx.arc(q[0], q[1], 8, 0, 2 * Math.PI);
        ctx.stroke();
      }
      if (S.names || selected || p === S.hover) {
        var name = labelOf(p, k);
        ctx.fillStyle = "#222";
        ctx.fillText(name === null ? D.points[p].name + " (unlabelled)" : name, q[0] + 7, q[1] - 6);
      }
    }
    S.drawn = drawn;
    document.getElementById("frame-text").textContent =
      "frame " + f + " / " + (NF - 1) + " (" + (f / (D.rate || 1)).toFixed(2) + " s), " + drawn + " markers";
    var cursor = document.getElementById("cursor");
    if (cursor) {
      var x = timelineX(f);
      cursor.setAttribute("x1", x);
      cursor.setAttribute("x2", x);
    }
  }

  // Timeline geometry: as the SVG was written (left margin, width).
  var tl = document.getElementById("timeline");
  var TL_LEFT = tl ? +tl.getAttribute("data-left") : 0, TL_W = tl ? +tl.getAttribute("width") : 0;
  function timelineX(f) { return TL_LEFT + (f / Math.max(NF, 1)) * (TL_W - TL_LEFT - 10); }

  function setFrame(f) {
    S.frame = Math.max(0, Math.min(NF - 1, Math.round(f)));
    slider.value = S.frame;
    draw();
  }
  function select(p, k) {
    if (p < 0 || k < 0) { S.sel = null; describe(); draw(); return; }
    var piece = D.points[p].pieces[k];
    S.sel = { point: p, piece: k };
    if (S.frame < piece[0] || S.frame > piece[1]) S.frame = piece[0];
    slider.value = S.frame;
    describe();
    draw();
  }
  function describe() {
    var d = document.getElementById("sel-desc"), sel = document.getElementById("fix-label");
    var apply = document.getElementById("fix-apply");
    if (!S.sel) { d.textContent = "Click a marker, a timeline bar or a review item."; apply.disabled = true; return; }
    var p = S.sel.point, pc = D.points[p].pieces[S.sel.piece], l = labelOf(p, S.sel.piece);
    d.textContent = "point " + p + " (" + (l === null ? D.points[p].name + ", unlabelled" : l) +
      "), frames " + pc[0] + "-" + pc[1] +
      (pc[2] === null ? "" : ", confidence " + pc[2].toFixed(3));
    sel.value = l === null ? "" : l;
    apply.disabled = false;
  }
  function fixesJson() {
    return JSON.stringify({
      format: "mocap-label-fixes/1", trial: D.trial, frames: NF, corrections: S.fixes
    }, null, 1);
  }
  function applyFix() {
    if (!S.sel) return;
    var p = S.sel.point, k = S.sel.piece, pc = D.points[p].pieces[k];
    var v = document.getElementById("fix-label").value;
    var to = v === "" ? null : v;
    S.fixes = S.fixes.filter(function (c) { return !(c.point === p && c.first === pc[0]); });
    if (to !== D.points[p].label) {
      S.fixes.push({ point: p, first: pc[0], last: pc[1], from: D.points[p].label, to: to });
      S.override[p + ":" + k] = to;
    } else {
      delete S.override[p + ":" + k];
    }
    document.getElementById("fixes-json").value = fixesJson();
    document.getElementById("fix-count").textContent = S.fixes.length + " correction(s)";
    document.getElementById("fix-download").disabled = S.fixes.length === 0;
    describe();
    draw();
  }
  function download() {
    var blob = new Blob([fixesJson()], { type: "application/json" });
    var a = document.createElement("a");
    a.href = URL.createObjectURL(blob);
    a.download = D.fixes_name;
    document.body.appendChild(a);
    a.click();
    setTimeout(function () { URL.revokeObjectURL(a.href); a.remove(); }, 1000);
  }
  function nearest(ev) {
    var r = canvas.getBoundingClientRect();
    var x = (ev.clientX - r.left) * canvas.width / r.width, y = (ev.clientY - r.top) * canvas.height / r.height;
    var best = -1, bd = 100;
    for (var p = 0; p < screen.length; p++) {
      var q = screen[p];
      if (!q) continue;
      var d = (q[0] - x) * (q[0] - x) + (q[1] - y) * (q[1] - y);
      if (d < bd) { bd = d; best = p; }
    }
    return best;
  }

  // Controls.
  var sel = document.getElementById("fix-label");
  sel.appendChild(new Option("(unlabelled: ghost or extra marker)", ""));
  D.labels.forEach(function (l) { sel.appendChild(new Option(l, l)); });
  slider.max = NF - 1;
  slider.addEventListener("input", function () { setFrame(+slider.value); });
  var play = document.getElementById("play");
  var last = 0;
  function tick(t) {
    if (!S.playing) return;
    if (last) {
      var f = S.frame + Math.max(1, Math.round((t - last) / 1000 * (D.rate || 60)));
      setFrame(f >= NF ? 0 : f);
    }
    last = t;
    requestAnimationFrame(tick);
  }
  play.addEventListener("click", function () {
    S.playing = !S.playing;
    play.textContent = S.playing ? "Pause" : "Play";
    last = 0;
    if (S.playing) requestAnimationFrame(tick);
  });
  document.getElementById("names").addEventListener("change", function (e) { S.names = e.target.checked; draw(); });
  var drag = null;
  canvas.addEventListener("mousedown", function (e) { drag = { x: e.clientX, y: e.clientY, moved: false }; });
  window.addEventListener("mouseup", function (e) {
    if (drag && !drag.moved && e.target === canvas) {
      var p = nearest(e);
      select(p, p >= 0 ? pieceAt(p, S.frame) : -1);
    }
    drag = null;
  });
  canvas.addEventListener("mousemove", function (e) {
    if (drag) {
      var dx = e.clientX - drag.x, dy = e.clientY - drag.y;
      if (Math.abs(dx) + Math.abs(dy) > 3) drag.moved = true;
      if (drag.moved) {
        S.az += dx * 0.01;
        S.el = Math.max(-1.5, Math.min(1.5, S.el + dy * 0.01));
        drag.x = e.clientX; drag.y = e.clientY;
        draw();
      }
      return;
    }
    var h = nearest(e);
    if (h !== S.hover) { S.hover = h; draw(); }
  });
  canvas.addEventListener("wheel", function (e) {
    e.preventDefault();
    S.zoom = Math.max(0.2, Math.min(20, S.zoom * (e.deltaY < 0 ? 1.1 : 1 / 1.1)));
    draw();
  }, { passive: false });
  if (tl) {
    tl.addEventListener("click", function (e) {
      var t = e.target;
      if (t.hasAttribute && t.hasAttribute("data-p")) {
        select(+t.getAttribute("data-p"), +t.getAttribute("data-k"));
        return;
      }
      var r = tl.getBoundingClientRect();
      var x = (e.clientX - r.left) * TL_W / r.width;
      if (x >= TL_LEFT) setFrame((x - TL_LEFT) / (TL_W - TL_LEFT - 10) * NF);
    });
  }
  Array.prototype.forEach.call(document.querySelectorAll("#review button"), function (b) {
    b.addEventListener("click", function () {
      select(+b.getAttribute("data-p"), +b.getAttribute("data-k"));
      canvas.scrollIntoView({ block: "nearest" });
    });
  });
  document.getElementById("fix-apply").addEventListener("click", applyFix);
  document.getElementById("fix-download").addEventListener("click", download);
  window.mocapViewer = { state: S, setFrame: setFrame, select: select, draw: draw, fixesJson: fixesJson };
  describe();
  setFrame(0);
})();
