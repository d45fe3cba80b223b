// The live view's page: frames from /ws drawn on a canvas (the plate from above) and in
// strip charts; buttons and clicks sent back as commands. Plain JavaScript, no build.
"use strict";
(function () {
  const CHARTS = [["u", "m"], ["v", "m"], ["alpha", "rad"], ["beta", "rad"], ["F_n", "N"]];
  const SPAN = 10.0;          // seconds shown in the strip charts
  const TRAIL = 2000;         // points of the ball's path
  const plate = document.getElementById("plate");
  const ctx = plate.getContext("2d");
  const charts = {};
  const hist = [];
  const trail = [];
  let half = [0.2, 0.2];
  window.frameCount = 0;
  window.lastFrame = null;
  window.drawn = null;

  for (const [name, unit] of CHARTS) {
    const c = document.createElement("canvas");
    c.width = 420; c.height = 86; c.id = "chart-" + name;
    document.getElementById("charts").appendChild(c);
    charts[name] = { canvas: c, unit: unit };
  }

  // plate axes: u to the right, v up; the plate's half-sizes fill the canvas
  function toPx(u, v) {
    const w = plate.width, h = plate.height, m = 20;
    return [m + (u + half[0]) / (2 * half[0]) * (w - 2 * m),
            h - m - (v + half[1]) / (2 * half[1]) * (h - 2 * m)];
  }
  function fromPx(x, y) {
    const w = plate.width, h = plate.height, m = 20;
    return [(x - m) / (w - 2 * m) * 2 * half[0] - half[0],
            (h - m - y) / (h - 2 * m) * 2 * half[1] - half[1]];
  }

  function drawPlate(f) {
    const w = plate.width, h = plate.height;
    ctx.clearRect(0, 0, w, h);
    const [x0, y0] = toPx(-half[0], half[1]);
    const [x1, y1] = toPx(half[0], -half[1]);
    ctx.fillStyle = "#eef3f7"; ctx.fillRect(x0, y0, x1 - x0, y1 - y0);
    ctx.strokeStyle = "#456"; ctx.lineWidth = 2; ctx.strokeRect(x0, y0, x1 - x0, y1 - y0);
    const [cx, cy] = toPx(0, 0);
    // downhill: the gravity component in the plate, g (sin b cos a, -sin a)
    if (f.alpha !== undefined && f.beta !== undefined) {
      const gu = Math.sin(f.beta) * Math.cos(f.alpha), gv = -Math.sin(f.alpha);
      const s = 0.5 * Math.min(w, h) / 0.35;      // 0.35 rad tilt: half the canvas
      ctx.strokeStyle = "#c60"; ctx.lineWidth = 3; ctx.beginPath();
      ctx.moveTo(cx, cy); ctx.lineTo(cx + gu * s, cy - gv * s); ctx.stroke();
    }
    if (trail.length > 1) {
      ctx.strokeStyle = "#79a"; ctx.lineWidth = 1; ctx.beginPath();
      trail.forEach(([u, v], i) => {
        const [x, y] = toPx(u, v); if (i) ctx.lineTo(x, y); else ctx.moveTo(x, y);
      });
      ctx.stroke();
    }
    if (f.u_ref !== undefined) {
      const [rx, ry] = toPx(f.u_ref, f.v_ref);
      ctx.strokeStyle = "#d22"; ctx.lineWidth = 2; ctx.beginPath();
      ctx.moveTo(rx - 8, ry); ctx.lineTo(rx + 8, ry); ctx.moveTo(rx, ry - 8);
      ctx.lineTo(rx, ry + 8); ctx.stroke();
    }
    const [bx, by] = toPx(f.u, f.v);
    const flying = f.gap !== undefined && f.gap > 0;
    const r = 9 + (flying ? Math.min(30, 2e3 * f.gap) : 0);
    ctx.beginPath(); ctx.arc(bx, by, r, 0, 2 * Math.PI);
    ctx.lineWidth = 2; ctx.strokeStyle = "#124";
    if (flying) { ctx.stroke(); } else { ctx.fillStyle = "#248"; ctx.fill(); ctx.stroke(); }
    window.drawn = { t: f.t, tick: f.tick, u: f.u, v: f.v, x: bx, y: by, flying: flying };
  }

  function drawChart(name) {
    const { canvas, unit } = charts[name];
    const g = canvas.getContext("2d"), w = canvas.width, h = canvas.height;
    g.clearRect(0, 0, w, h);
    const pts = hist.filter((f) => f[name] !== undefined);
    g.fillStyle = "#333"; g.font = "12px sans-serif";
    g.fillText(name + " (" + unit + ")", 4, 12);
    if (pts.length < 2) return;
    const t1 = pts[pts.length - 1].t, t0 = t1 - SPAN;
    let lo = Infinity, hi = -Infinity;
    for (const f of pts) { lo = Math.min(lo, f[name]); hi = Math.max(hi, f[name]); }
    if (hi - lo < 1e-12) { hi += 1e-6; lo -= 1e-6; }
    g.strokeStyle = "#248"; g.lineWidth = 1.5; g.beginPath();
    pts.forEach((f, i) => {
      const x = (f.t - t0) / SPAN * w, y = h - 4 - (f[name] - lo) / (hi - lo) * (h - 20);
      if (i) g.lineTo(x, y); else g.moveTo(x, y);
    });
    g.stroke();
    g.fillText(pts[pts.length - 1][name].toPrecision(4), w - 70, 12);
  }

  function show(f) {
    window.frameCount += 1;
    window.lastFrame = f;
    if (f.half_u) half = [f.half_u, f.half_v];
    if (f.title) document.getElementById("title").textContent = f.title;
    hist.push(f);
    while (hist.length && hist[0].t < f.t - SPAN) hist.shift();
    trail.push([f.u, f.v]);
    if (trail.length > TRAIL) trail.shift();
    drawPlate(f);
    for (const [name] of CHARTS) drawChart(name);
    document.getElementById("clock").textContent = "t = " + f.t.toFixed(3) + " s";
    document.getElementById("rt").textContent =
      "real time x" + (f.rt === null ? "-" : f.rt.toFixed(2));
    document.getElementById("status").textContent = f.status;
  }

  // the run's token came in the page's URL; the WebSocket needs it too
  const token = new URLSearchParams(location.search).get("token") || "";
  const ws = new WebSocket("ws://" + location.host + "/ws?token=" + encodeURIComponent(token));
  ws.onmessage = (ev) => show(JSON.parse(ev.data));
  ws.onclose = () => { document.getElementById("status").textContent += " (disconnected)"; };
  const send = (cmd) => { if (ws.readyState === 1) ws.send(JSON.stringify(cmd)); };
  window.sendCommand = send;
  for (const id of ["pause", "resume", "stop"]) {
    document.getElementById(id).onclick = () => send({ cmd: id });
  }
  plate.addEventListener("click", (ev) => {
    const rect = plate.getBoundingClientRect();
    const [u, v] = fromPx(ev.clientX - rect.left, ev.clientY - rect.top);
    send({ cmd: "click", u: u, v: v });
  });
  window.toPx = toPx;
})();
