// walker live: the browser client of `walker serve` (docs/live.md#browser).
// Draws the physical room and the virtual world from the server's answers, walks a user by
// keyboard or by replaying a walk, and streams a WebXR headset's pose in immersive-vr mode,
// rendering the virtual world from the redirected pose. No dependencies.

const $ = (id) => document.getElementById(id);
const params = new URLSearchParams(location.search);
const state = {
  room: null, ws: null, welcome: null, answer: null, seq: 0, resets: 0, sent: new Map(),
  pose: null, walk: null, trail: { physical: [], virtual: [] }, others: [], rtt: [],
  turning: 0, keys: new Set(), error: "",
};
window.walkerLive = state; // for the tests and the curious

// --- drawing ------------------------------------------------------------------------------------
function bounds(rings) {
  let b = [Infinity, Infinity, -Infinity, -Infinity];
  for (const [x, y] of rings[0]) b = [Math.min(b[0], x), Math.min(b[1], y), Math.max(b[2], x), Math.max(b[3], y)];
  return b;
}
function view(canvas, rings) {
  const [x0, y0, x1, y1] = bounds(rings), pad = 20;
  const s = Math.min((canvas.width - 2 * pad) / (x1 - x0), (canvas.height - 2 * pad) / (y1 - y0));
  return { s, f: (x, y) => [pad + (x - x0) * s, canvas.height - pad - (y - y0) * s] };
}
function drawWorld(canvas, world, pose, trail, others, radius, trigger) {
  const g = canvas.getContext("2d"), v = view(canvas, world.rings);
  g.clearRect(0, 0, canvas.width, canvas.height);
  world.rings.forEach((ring, k) => {
    g.beginPath();
    ring.forEach(([x, y], i) => (i ? g.lineTo(...v.f(x, y)) : g.moveTo(...v.f(x, y))));
    g.closePath();
    g.fillStyle = k === 0 ? "#fbfbf8" : "#8a8f99";
    g.strokeStyle = "#333"; g.lineWidth = 3;
    g.fill(); g.stroke();
  });
  if (trail.length > 1) {
    g.beginPath(); g.strokeStyle = "#4a7bd0"; g.lineWidth = 2;
    trail.forEach(([x, y], i) => (i ? g.lineTo(...v.f(x, y)) : g.moveTo(...v.f(x, y))));
    g.stroke();
  }
  for (const o of others) circle(g, v, o, radius, "#c0504d");
  if (pose) {
    if (trigger) {
      g.beginPath(); g.setLineDash([6, 6]); g.strokeStyle = "#e0a000";
      g.arc(...v.f(pose.x_m, pose.y_m), trigger * v.s, 0, 2 * Math.PI); g.stroke(); g.setLineDash([]);
    }
    circle(g, v, pose, radius, "#2a5db0");
  }
}
function circle(g, v, p, r, colour) {
  const [cx, cy] = v.f(p.x_m, p.y_m);
  g.beginPath(); g.fillStyle = colour; g.globalAlpha = 0.6;
  g.arc(cx, cy, r * v.s, 0, 2 * Math.PI); g.fill(); g.globalAlpha = 1;
  g.beginPath(); g.strokeStyle = "#000"; g.lineWidth = 3; g.moveTo(cx, cy);
  g.lineTo(cx + Math.cos(p.heading_rad) * r * 1.6 * v.s, cy - Math.sin(p.heading_rad) * r * 1.6 * v.s);
  g.stroke();
}
function draw() {
  if (!state.room) return;
  const a = state.answer, r = state.room;
  drawWorld($("physical"), r.physical, a ? a.physical : state.pose, state.trail.physical,
            a ? a.others : [], r.user_radius_m, r.trigger_m);
  drawWorld($("virtual"), r.virtual, a ? a.virtual : null, state.trail.virtual, [], r.user_radius_m, 0);
  const box = $("instruction");
  if (!a) { box.textContent = state.ws ? "connecting…" : "—"; return; }
  const act = a.safety.action;
  box.dataset.action = act;
  box.className = act === "go" ? "" : act;
  box.textContent = act === "stop" ? "STOP" : act === "reset"
    ? `RESET: turn ${a.reset.turn_left_rad > 0 ? "left" : "right"} ${Math.abs(a.reset.turn_left_rad * 180 / Math.PI).toFixed(0)}°`
    : "walk";
  $("frame").textContent = a.frame;
  $("reset").textContent = a.reset.state;
  $("resets").textContent = state.resets;
  $("gains").textContent = `rot ${a.gains.rotation.toFixed(3)} · trans ${a.gains.translation.toFixed(3)} · curv ${a.gains.curvature_rad_per_s.toFixed(3)} rad/s`;
  $("warnings").textContent = a.warnings.map((w) => w.code + (w.gap_m !== undefined ? ` ${w.gap_m.toFixed(2)} m` : "")).join(", ") || "none";
  $("error").textContent = [state.error, ...a.safety.reasons].filter(Boolean).join(" · ");
  const n = state.rtt.length;
  if (n) { const s = [...state.rtt].sort((p, q) => p - q); $("rtt").textContent = `${s[Math.floor(n / 2)].toFixed(1)} ms (median of ${n})`; }
}

// --- walking --------------------------------------------------------------------------------------
const SPEED_MPS = 1.4, TURN_RAD_PER_S = Math.PI / 2;
function nextPose(dt) {
  const p = { ...state.pose }, a = state.answer, mode = $("walk").value;
  if (mode === "keys") {
    const k = state.keys;
    const fwd = (k.has("ArrowUp") || k.has("w")) - (k.has("ArrowDown") || k.has("s"));
    const turn = (k.has("ArrowLeft") || k.has("a")) - (k.has("ArrowRight") || k.has("d"));
    p.heading_rad += turn * TURN_RAD_PER_S * dt;
    p.x_m += Math.cos(p.heading_rad) * fwd * SPEED_MPS * dt;
    p.y_m += Math.sin(p.heading_rad) * fwd * SPEED_MPS * dt;
  } else if (mode === "wall") {
    // walk straight; when told to reset, turn as instructed, then walk on
    if (a && a.safety.action === "reset" && Math.abs(a.reset.turn_left_rad) > 1e-6) {
      const step = Math.min(Math.abs(a.reset.turn_left_rad), TURN_RAD_PER_S * dt);
      p.heading_rad += Math.sign(a.reset.turn_left_rad) * step;
    } else if (!a || a.safety.action !== "stop") {
      p.x_m += Math.cos(p.heading_rad) * SPEED_MPS * dt;
      p.y_m += Math.sin(p.heading_rad) * SPEED_MPS * dt;
    }
  } else if (mode === "file" && state.walk) {
    const row = state.walk.rows[Math.min(state.walk.i++, state.walk.rows.length - 1)];
    return { x_m: row[1], y_m: row[2], heading_rad: row[3] };
  }
  return p;
}
function send(pose) {
  if (!state.ws || state.ws.readyState !== 1 || !state.welcome) return;
  state.seq += 1;
  state.sent.set(state.seq, performance.now());
  state.pose = pose;
  state.ws.send(JSON.stringify({ type: "pose", seq: state.seq, t_s: performance.now() / 1000, ...pose }));
}
function onAnswer(a) {
  const t = state.sent.get(a.seq);
  if (t !== undefined) { state.rtt.push(performance.now() - t); if (state.rtt.length > 200) state.rtt.shift(); state.sent.delete(a.seq); }
  if (a.reset.state === "start") state.resets += 1;
  state.answer = a;
  state.pose = a.physical;
  for (const w of ["physical", "virtual"]) {
    state.trail[w].push([a[w].x_m, a[w].y_m]);
    if (state.trail[w].length > 5000) state.trail[w].shift();
  }
}
let ticker = null;
function start() {
  const period = 1 / state.welcome.rate_hz;
  let last = performance.now();
  ticker = setInterval(() => {
    const now = performance.now(), dt = Math.min((now - last) / 1000, 4 * period);
    last = now;
    if (!inXR && state.sent.size < 3) send(nextPose(dt));
    draw();
  }, period * 1000);
}
function startPose() {
  if (params.has("x")) return { x_m: +params.get("x"), y_m: +(params.get("y") || 0), heading_rad: +(params.get("heading") || 0) };
  const [x0, y0, x1, y1] = bounds(state.room.physical.rings);
  return { x_m: (x0 + x1) / 2, y_m: (y0 + y1) / 2, heading_rad: 0 };
}
function connect() {
  if (state.ws) state.ws.close();
  const ws = new WebSocket(`${location.protocol === "https:" ? "wss" : "ws"}://${location.host}/`);
  state.ws = ws; state.welcome = null; state.answer = null; state.error = "";
  ws.onopen = () => {
    $("conn").textContent = "joining…";
    const join = { type: "join", v: 1, user: +$("user").value, ...(state.pose = startPose()), t_s: performance.now() / 1000 };
    if ($("token").value) join.token = $("token").value;
    ws.send(JSON.stringify(join));
  };
  ws.onmessage = (ev) => {
    const m = JSON.parse(ev.data);
    if (m.type === "welcome") {
      state.welcome = m; state.room = m.room; state.pose = m.physical;
      $("conn").textContent = `user ${m.user}${m.resumed ? " (resumed)" : ""} · ${m.rate_hz} Hz`;
      if (!ticker) start();
    } else if (m.type === "frame") onAnswer(m);
    else if (m.type === "error") { state.error = m.reason; $("error").textContent = m.reason; }
  };
  ws.onclose = (ev) => { $("conn").textContent = `closed (${ev.code}${ev.reason ? ": " + ev.reason : ""})`; clearInterval(ticker); ticker = null; };
}

// --- WebXR: the headset's pose in, the virtual world rendered from the redirected pose -------------
let inXR = false;
const WALL_M = 2.5;
function wallMesh(rings) {
  const v = [];
  for (const ring of rings) for (let i = 0; i < ring.length; i++) {
    const [ax, ay] = ring[i], [bx, by] = ring[(i + 1) % ring.length];
    const nx = -(by - ay), ny = bx - ax, l = Math.hypot(nx, ny) || 1;
    // walker (x, y) is WebXR (x, −z); y is up
    const quad = [[ax, 0, -ay], [bx, 0, -by], [bx, WALL_M, -by], [ax, 0, -ay], [bx, WALL_M, -by], [ax, WALL_M, -ay]];
    for (const q of quad) v.push(...q, nx / l, 0, -ny / l);
  }
  return new Float32Array(v);
}
function quatYaw(q) { // heading (walker convention) of the viewer's forward (−z)
  const [x, y, z, w] = [q.x, q.y, q.z, q.w];
  const fx = -(2 * (x * z + w * y)), fz = -(1 - 2 * (x * x + y * y));
  return Math.atan2(-fz, fx);
}
async function enterXR() {
  const session = await navigator.xr.requestSession("immersive-vr", { requiredFeatures: ["local-floor"] });
  const canvas = document.createElement("canvas");
  const gl = canvas.getContext("webgl", { xrCompatible: true });
  session.updateRenderState({ baseLayer: new XRWebGLLayer(session, gl) });
  const floor = await session.requestReferenceSpace("local-floor");
  const prog = gl.createProgram();
  for (const [kind, src] of [[gl.VERTEX_SHADER, "attribute vec3 p; attribute vec3 n; uniform mat4 P, V; varying float s; void main(){ s = 0.45 + 0.55*abs(dot(n, normalize(vec3(0.4,0.8,0.3)))); gl_Position = P*V*vec4(p,1.0);}"],
                             [gl.FRAGMENT_SHADER, "precision mediump float; varying float s; void main(){ gl_FragColor = vec4(vec3(0.75,0.78,0.85)*s, 1.0);}"]]) {
    const sh = gl.createShader(kind); gl.shaderSource(sh, src); gl.compileShader(sh); gl.attachShader(prog, sh);
  }
  gl.linkProgram(prog);
  const mesh = wallMesh(state.room.virtual.rings), buf = gl.createBuffer();
  gl.bindBuffer(gl.ARRAY_BUFFER, buf); gl.bufferData(gl.ARRAY_BUFFER, mesh, gl.STATIC_DRAW);
  inXR = true;
  session.addEventListener("end", () => { inXR = false; });
  const frame = (t, xrFrame) => {
    session.requestAnimationFrame(frame);
    const head = xrFrame.getViewerPose(floor);
    if (!head) return;
    const p = head.transform.position;
    if (state.sent.size < 3) send({ x_m: p.x, y_m: -p.z, heading_rad: quatYaw(head.transform.orientation) });
    // physical → virtual: the last answer's poses give the offset of the reference space
    let space = floor;
    const a = state.answer;
    if (a) {
      const phi = a.virtual.heading_rad - a.physical.heading_rad, c = Math.cos(-phi), s = Math.sin(-phi);
      const vx = a.virtual.x_m, vz = -a.virtual.y_m; // R(−φ) about +y applied to the virtual position
      const rx = c * vx + s * vz, rz = -s * vx + c * vz;
      space = floor.getOffsetReferenceSpace(new XRRigidTransform(
        { x: a.physical.x_m - rx, y: 0, z: -a.physical.y_m - rz },
        { x: 0, y: Math.sin(-phi / 2), z: 0, w: Math.cos(-phi / 2) }));
    }
    const pose = xrFrame.getViewerPose(space), layer = session.renderState.baseLayer;
    gl.bindFramebuffer(gl.FRAMEBUFFER, layer.framebuffer);
    gl.clearColor(0.55, 0.7, 0.9, 1); gl.enable(gl.DEPTH_TEST);
    gl.clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT);
    gl.useProgram(prog);
    const ap = gl.getAttribLocation(prog, "p"), an = gl.getAttribLocation(prog, "n");
    gl.bindBuffer(gl.ARRAY_BUFFER, buf);
    gl.enableVertexAttribArray(ap); gl.vertexAttribPointer(ap, 3, gl.FLOAT, false, 24, 0);
    gl.enableVertexAttribArray(an); gl.vertexAttribPointer(an, 3, gl.FLOAT, false, 24, 12);
    for (const v of pose.views) {
      const vp = layer.getViewport(v);
      gl.viewport(vp.x, vp.y, vp.width, vp.height);
      gl.uniformMatrix4fv(gl.getUniformLocation(prog, "P"), false, v.projectionMatrix);
      gl.uniformMatrix4fv(gl.getUniformLocation(prog, "V"), false, v.transform.inverse.matrix);
      gl.drawArrays(gl.TRIANGLES, 0, mesh.length / 6);
    }
  };
  session.requestAnimationFrame(frame);
}

// --- wiring ------------------------------------------------------------------------------------------
addEventListener("keydown", (e) => state.keys.add(e.key));
addEventListener("keyup", (e) => state.keys.delete(e.key));
$("connect").onclick = connect;
$("walk").onchange = () => { if ($("walk").value === "file") $("walkfile").click(); };
$("walkfile").onchange = async () => {
  const text = await $("walkfile").files[0].text();
  const rows = text.trim().split(/\r?\n/).filter((l) => /^[-\d.]/.test(l)).map((l) => l.split(",").map(Number));
  state.walk = { rows, i: 0 };
};
$("xr").onclick = () => enterXR().catch((e) => { $("error").textContent = `WebXR: ${e.message}`; });
if (navigator.xr) navigator.xr.isSessionSupported("immersive-vr").then((ok) => { $("xr").disabled = !ok; });
if (params.has("user")) $("user").value = params.get("user");
if (params.has("walk")) $("walk").value = params.get("walk");
fetch("room.json").then((r) => r.json()).then((room) => {
  state.room = room; draw();
  if (params.has("connect")) connect();
});
