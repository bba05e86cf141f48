// The crew's advisory page: one EventSource, one canvas, no libraries, no network but this
// endpoint. Everything drawn comes from payloads the endpoint has already checked.
"use strict";
(function () {
  const S = { entries: {}, link: { alive: false, seen: false, since: null }, crew: null,
    offset: 0, showUnc: false, showFuel: true, connected: false, acked: null, dirty: false };
  window.advisory = { latencies: [], draws: 0, state: S };
  const $ = (id) => document.getElementById(id);
  const canvas = $("map"), ctx = canvas.getContext("2d");
  const grids = { key: null, burning: null, unc: null, fuel: null };

  // -- data ----------------------------------------------------------------------------------
  const bytes = (b64) => Uint8Array.from(atob(b64), (c) => c.charCodeAt(0));
  const now = () => Date.now() / 1000 + S.offset;  // the endpoint's clock
  const bySchema = (name) => Object.values(S.entries).filter((e) => e.schema === name);
  const one = (name) => bySchema(name)[0] || null;
  const belief = () => one("belief");
  const advisory = () => one("advisory");
  function drops() {
    const a = advisory();
    if (!a) return [];
    const p = a.payload;
    if (p.drops && p.drops.length) return p.drops;
    return p.drop ? [Object.assign({}, p.drop, { aoa: p.aoa, keepout: p.keepout, t_min: p.next_drop_t_min })] : [];
  }
  function tNow() {
    let t = null;
    for (const e of Object.values(S.entries)) {
      if (e.schema === "ack" || e.schema === "incident") continue;
      if (t === null || e.payload.t_min > t) t = e.payload.t_min;
    }
    return t;
  }

  // -- geometry: WGS84 near the grid's north-west corner to fractional (row, col) -----------
  function projector(b) {
    const o = b.origin, rad = Math.PI / 180, a = 6378137, e2 = 0.00669437999014;
    const s = Math.sin(o.lat * rad), w = Math.sqrt(1 - e2 * s * s);
    const mLat = (a * (1 - e2)) / (w * w * w) * rad, mLon = (a / w) * Math.cos(o.lat * rad) * rad;
    return (lat, lon) => [-(lat - o.lat) * mLat / b.cell_m - 0.5, (lon - o.lon) * mLon / b.cell_m - 0.5];
  }

  // -- drawing -------------------------------------------------------------------------------
  function fit() {
    const r = canvas.getBoundingClientRect(), dpr = window.devicePixelRatio || 1;
    const w = Math.max(1, Math.round(r.width * dpr)), h = Math.max(1, Math.round(r.height * dpr));
    if (canvas.width !== w || canvas.height !== h) { canvas.width = w; canvas.height = h; }
  }
  function schedule() { if (!S.dirty) { S.dirty = true; requestAnimationFrame(draw); } }
  function draw() {
    S.dirty = false;
    fit();
    const b = belief();
    ctx.fillStyle = "#000";
    ctx.fillRect(0, 0, canvas.width, canvas.height);
    $("map-empty").hidden = !!b;
    if (!b) { updatePanel(); return; }
    const p = b.payload;
    if (grids.key !== b.key + ":" + b.received) {
      grids.key = b.key + ":" + b.received;
      grids.burning = bytes(p.burning); grids.unc = bytes(p.uncertainty); grids.fuel = bytes(p.fuel);
    }
    const cs = Math.min(canvas.width / p.cols, canvas.height / p.rows);
    const ox = (canvas.width - cs * p.cols) / 2, oy = (canvas.height - cs * p.rows) / 2;
    const X = (col) => ox + (col + 0.5) * cs, Y = (row) => oy + (row + 0.5) * cs;
    const img = ctx.createImageData(p.cols, p.rows), d = img.data;
    let fmax = 1, umax = 1;
    for (let i = 0; i < grids.fuel.length; i++) {
      if (grids.fuel[i] > fmax) fmax = grids.fuel[i];
      if (grids.unc[i] > umax) umax = grids.unc[i];
    }
    for (let i = 0; i < p.rows * p.cols; i++) {
      let r = 20, g = 20, bl = 20;
      if (S.showFuel) { const f = grids.fuel[i] / fmax; r = 10; g = 30 + 90 * f; bl = 10; }
      if (S.showUnc) {  // scaled to the map's largest uncertainty, so it shows at any level
        const u = grids.unc[i] / umax; r += (190 - r) * u; g += (0 - g) * u; bl += (255 - bl) * u;
      }
      if (grids.burning[i]) { r = 255; g = 59; bl = 0; }
      d[4 * i] = r; d[4 * i + 1] = g; d[4 * i + 2] = bl; d[4 * i + 3] = 255;
    }
    const off = document.createElement("canvas");
    off.width = p.cols; off.height = p.rows;
    off.getContext("2d").putImageData(img, 0, 0);
    ctx.imageSmoothingEnabled = false;
    ctx.drawImage(off, ox, oy, cs * p.cols, cs * p.rows);
    ctx.strokeStyle = "#888"; ctx.lineWidth = 2; ctx.strokeRect(ox, oy, cs * p.cols, cs * p.rows);
    const info = one("incident");
    const lw = Math.max(2, canvas.width / 400), font = Math.max(14, Math.round(canvas.width / 60));
    ctx.font = `700 ${font}px system-ui, sans-serif`;
    if (info && info.payload.rows === p.rows && info.payload.cols === p.cols) {
      ctx.strokeStyle = "#0ff"; ctx.fillStyle = "#0ff"; ctx.lineWidth = 2 * lw;
      for (const a of info.payload.areas) {
        const x0 = X(a.cols[0] - 0.5), y0 = Y(a.rows[0] - 0.5);
        ctx.strokeRect(x0, y0, (a.cols[1] - a.cols[0] + 1) * cs, (a.rows[1] - a.rows[0] + 1) * cs);
        ctx.fillText(a.name, x0, y0 - 6);
      }
    }
    const proj = projector(p);
    const at = (lat, lon) => { const [r, c] = proj(lat, lon); return [X(c), Y(r)]; };
    for (const dr of drops()) {
      ctx.beginPath();
      dr.keepout.forEach((v, k) => { const [x, y] = at(v[0], v[1]); k ? ctx.lineTo(x, y) : ctx.moveTo(x, y); });
      ctx.closePath();
      ctx.fillStyle = "rgba(255,220,0,0.28)"; ctx.fill();
      ctx.strokeStyle = "#ffdc00"; ctx.lineWidth = 2 * lw; ctx.stroke();
      const [ax, ay] = at(dr.aoa.from.lat, dr.aoa.from.lon), [bx, by] = at(dr.aoa.to.lat, dr.aoa.to.lon);
      ctx.setLineDash([4 * lw, 3 * lw]); ctx.beginPath(); ctx.moveTo(ax, ay); ctx.lineTo(bx, by); ctx.stroke();
      ctx.setLineDash([]);
      arrow(ax, ay, bx, by, 6 * lw);
      const [px, py] = at(dr.lat, dr.lon);
      ctx.strokeStyle = "#08f"; ctx.fillStyle = "#08f"; ctx.lineWidth = 3 * lw;
      if (dr.shape === "line") {
        const len = Math.hypot(bx - ax, by - ay) || 1, ux = (bx - ax) / len, uy = (by - ay) / len;
        const half = 4.5 * cs;
        ctx.beginPath(); ctx.moveTo(px - ux * half, py - uy * half); ctx.lineTo(px + ux * half, py + uy * half);
        ctx.lineWidth = Math.max(3 * lw, 2 * cs); ctx.stroke();
      } else {
        ctx.beginPath(); ctx.arc(px, py, Math.max(3 * cs, 8 * lw), 0, 2 * Math.PI); ctx.stroke();
      }
      ctx.fillStyle = "#fff"; ctx.fillText(`DROP ${dr.type}`, px + 10 * lw, py - 10 * lw);
    }
    const labels = [];  // the aircraft labels placed so far: a label that would overlap one moves down
    for (const e of bySchema("aircraft")) {
      const a = e.payload, [r, c] = proj(a.lat, a.lon);
      const outside = r < -0.5 || c < -0.5 || r > p.rows - 0.5 || c > p.cols - 0.5;
      const x = X(Math.min(Math.max(c, -0.5), p.cols - 0.5)), y = Y(Math.min(Math.max(r, -0.5), p.rows - 0.5));
      const sz = 7 * lw;
      ctx.lineWidth = lw; ctx.strokeStyle = "#000";
      ctx.fillStyle = a.kind === "helicopter" ? "#f0f" : "#fff";
      ctx.beginPath();
      if (a.kind === "helicopter") ctx.arc(x, y, sz, 0, 2 * Math.PI);
      else { ctx.moveTo(x, y - sz); ctx.lineTo(x + sz, y); ctx.lineTo(x, y + sz); ctx.lineTo(x - sz, y); ctx.closePath(); }
      if (outside) { ctx.strokeStyle = ctx.fillStyle; ctx.lineWidth = 2 * lw; ctx.stroke(); } else { ctx.fill(); ctx.stroke(); }
      ctx.fillStyle = "#fff";
      const text = `${a.id} ${Math.round(a.alt_m)} m`, w = ctx.measureText(text).width;
      let ly = y + sz;
      while (labels.some((o) => x + sz + 4 < o.x + o.w && o.x < x + sz + 4 + w && Math.abs(o.y - ly) < font)) ly += font;
      labels.push({ x: x + sz + 4, y: ly, w });
      ctx.fillText(text, x + sz + 4, ly);
    }
    window.advisory.draws++;
    if (!window.advisory.firstDraw) window.advisory.firstDraw = performance.now();
    if (typeof p.sent_unix_ms === "number") window.advisory.latencies.push(Date.now() - p.sent_unix_ms);
    updatePanel();
  }
  function arrow(ax, ay, bx, by, s) {
    const ang = Math.atan2(by - ay, bx - ax);
    ctx.fillStyle = "#ffdc00"; ctx.beginPath(); ctx.moveTo(bx, by);
    ctx.lineTo(bx - s * Math.cos(ang - 0.4), by - s * Math.sin(ang - 0.4));
    ctx.lineTo(bx - s * Math.cos(ang + 0.4), by - s * Math.sin(ang + 0.4)); ctx.closePath(); ctx.fill();
  }

  // -- panel: countdown, banners, age, acknowledgement --------------------------------------
  function mmss(s) { s = Math.max(0, Math.round(s)); return `${String(Math.floor(s / 60)).padStart(2, "0")}:${String(s % 60).padStart(2, "0")}`; }
  function updatePanel() {
    const b = belief(), a = advisory(), t = tNow(), n = now();
    $("t-min").textContent = t === null ? "-" : String(t);
    const info = one("incident");
    $("incident-name").textContent = info ? info.payload.name : (S.incident || "-");
    const alive = S.link.alive && S.connected;
    const age = $("age");
    if (b) {
      const s = Math.max(0, n - b.received);
      age.textContent = `data ${s < 90 ? Math.round(s) + " s" : Math.round(s / 60) + " min"} old`;
      // frozen data is never shown as fresh: without the ground station the pill is red
      age.className = "pill " + (!alive ? "bad" : s < 10 ? "ok" : s < 70 ? "warn" : "bad");
    } else { age.textContent = "no data"; age.className = "pill bad"; }
    const pill = $("link-pill");
    pill.textContent = alive ? "GCS OK" : "GCS LOST"; pill.className = "pill " + (alive ? "ok" : "bad");
    $("lost").hidden = !S.connected || S.link.alive;
    $("lost-detail").textContent = S.link.seen ? `since ${new Date((S.link.since - S.offset) * 1000).toLocaleTimeString()}, data frozen` : "not connected yet";
    $("endpoint-lost").hidden = S.connected;
    document.body.classList.toggle("stale", !alive);
    const ed = a && a.payload.early_dispatch;
    $("dispatch").hidden = !(ed && ed.recommended);
    if (ed && ed.recommended) $("dispatch-detail").textContent = ed.predicted_ring_m ? `predicted ring ${Math.round(ed.predicted_ring_m)} m` : "";
    const ds = drops(), next = a ? a.payload.next_drop_t_min : null;
    const cd = $("countdown");
    if (alive && next !== null && next !== undefined && t !== null) {  // no countdown from frozen data
      const base = Math.max(...Object.values(S.entries).filter((e) => e.payload.t_min === t).map((e) => e.received));
      cd.textContent = mmss((next - t) * 60 - (n - base));
    } else cd.textContent = "--:--";
    $("drop-info").textContent = ds.length
      ? ds.map((d) => `${d.shape === "line" ? "LINE" : "POINT"} drop "${d.type}" at ${d.lat.toFixed(5)}, ${d.lon.toFixed(5)}`).join("; ")
      : "no drop advised";
    const ack = $("ack"), dropT = ds.length ? (ds[0].t_min ?? next) : null;
    const mine = S.crew ? S.entries[`wildfire/${S.incident}/ack/${S.crew}`] : null;
    const done = mine && dropT !== null && mine.payload.drop_t_min === dropT;
    ack.disabled = !alive || dropT === null || done;
    ack.classList.toggle("done", !!done);
    ack.textContent = done ? "DROP ACKNOWLEDGED" : "ACKNOWLEDGE DROP";
    if (ack.dataset.dropT !== (dropT === null ? "" : String(dropT))) $("ack-status").textContent = "";
    ack.dataset.dropT = dropT === null ? "" : String(dropT);
  }
  $("ack").addEventListener("click", async () => {
    const dropT = Number($("ack").dataset.dropT);
    if (!Number.isInteger(dropT)) return;
    $("ack-status").textContent = "sending...";
    try {
      const r = await fetch("/ack", { method: "POST", headers: { "Content-Type": "application/json" },
        body: JSON.stringify({ drop_t_min: dropT }) });
      const j = await r.json();
      $("ack-status").textContent = r.ok ? `sent for the drop at t = ${dropT} (${j.sent.utc.slice(11, 19)} UTC)` : j.error;
    } catch (err) { $("ack-status").textContent = "not sent: endpoint unreachable"; }
  });
  for (const [id, field] of [["toggle-unc", "showUnc"], ["toggle-fuel", "showFuel"]]) {
    $(id).addEventListener("click", () => {
      S[field] = !S[field]; $(id).setAttribute("aria-pressed", String(S[field])); grids.key = null; schedule();
    });
  }
  window.addEventListener("resize", schedule);

  // -- the event stream ----------------------------------------------------------------------
  const es = new EventSource("/events");
  es.addEventListener("open", () => { S.connected = true; schedule(); });
  es.addEventListener("error", () => { S.connected = false; updatePanel(); });
  es.addEventListener("hello", (m) => { const h = JSON.parse(m.data); S.crew = h.crew; S.incident = h.incident; S.entries = {}; schedule(); });
  es.addEventListener("clock", (m) => { S.offset = JSON.parse(m.data).now - Date.now() / 1000; });
  es.addEventListener("link", (m) => { S.link = JSON.parse(m.data); schedule(); });
  es.addEventListener("entry", (m) => { const e = JSON.parse(m.data); S.entries[e.key] = e; schedule(); });
  setInterval(updatePanel, 250);
})();
