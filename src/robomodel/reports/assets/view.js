// robomodel's 3D view of a robot: draws the frames robomodel computed (nothing is computed
// here but where to put each shape). THREE and OrbitControls are defined before this runs,
// in the same page (three.js r170, MIT; see three.LICENSE). Data: the JSON script tag
// #robomodel-scene, arrays as base64 little-endian float64 (mesh vertices float32, their
// triangles uint32).
"use strict";
(function () {
  const data = JSON.parse(document.getElementById("robomodel-scene").textContent);

  function bytesOf(text) {
    const raw = atob(text);
    const bytes = new Uint8Array(raw.length);
    for (let i = 0; i < raw.length; i++) bytes[i] = raw.charCodeAt(i);
    return bytes.buffer;
  }
  const f64 = (text) => new Float64Array(bytesOf(text));

  const N = data.samples, n = data.joints.length, P = 2 * n + 2, K = data.named.length;
  const T = f64(data.t), Q = f64(data.q), S = f64(data.skeleton);
  const LF = f64(data.link_frames), AX = f64(data.joint_axes), TF = f64(data.tool_frame);
  const NF = f64(data.named_frames);
  const hasMotion = N > 1;
  const meshData = data.meshes.map((m) => ({
    link: m.link, part: m.part, placement: f64(m.placement),
    vertices: new Float32Array(bytesOf(m.vertices)), faces: new Uint32Array(bytesOf(m.faces)),
  }));
  const cloud = data.points;
  const cloudXYZ = cloud ? f64(cloud.xyz) : new Float64Array(0);
  const cloudValues = cloud ? f64(cloud.values) : new Float64Array(0);

  // ---- where things are, from the data (float64, as robomodel computed them) ----
  function point(k, p) {
    const o = (k * P + p) * 3;
    return [S[o], S[o + 1], S[o + 2]];
  }
  function indexAt(t) {
    if (!(t > T[0])) return 0;
    if (t >= T[N - 1]) return N - 1;
    let lo = 0, hi = N - 1;
    while (hi - lo > 1) {
      const mid = (lo + hi) >> 1;
      if (T[mid] <= t) lo = mid; else hi = mid;
    }
    return t - T[lo] <= T[hi] - t ? lo : hi;
  }
  function jointOrigins(k) {
    const out = [];
    for (let i = 0; i < n; i++) out.push(point(k, 2 * i + 1));
    return out;
  }
  function linkOrigins(k) {
    const out = [];
    for (let i = 0; i < n; i++) out.push(point(k, 2 * i + 2));
    return out;
  }
  function axis(k, i) {
    const o = (k * n + i) * 3;
    return [AX[o], AX[o + 1], AX[o + 2]];
  }
  function frame34(array, offset) {
    // a row-major 3x4 [R | p] as a THREE.Matrix4
    const m = new THREE.Matrix4();
    const a = array;
    const o = offset;
    m.set(a[o], a[o + 1], a[o + 2], a[o + 3], a[o + 4], a[o + 5], a[o + 6], a[o + 7],
      a[o + 8], a[o + 9], a[o + 10], a[o + 11], 0, 0, 0, 1);
    return m;
  }

  // ---- the scene's size: every point of every sample ----
  const box = new THREE.Box3();
  const v = new THREE.Vector3();
  for (let k = 0; k < N; k++) {
    for (let p = 0; p < P; p++) box.expandByPoint(v.fromArray(point(k, p)));
    for (let j = 0; j < K; j++) {
      const o = ((k * K + j) * 12);
      box.expandByPoint(v.set(NF[o + 3], NF[o + 7], NF[o + 11]));
    }
  }
  for (let i = 0; i < cloudValues.length; i++) box.expandByPoint(v.fromArray(cloudXYZ, 3 * i));
  const center = box.getCenter(new THREE.Vector3());
  const L = Math.max(box.getSize(new THREE.Vector3()).length() / 2, 0.05);
  const r = 0.03 * L;

  // ---- renderer, camera, controls ----
  const holder = document.getElementById("view");
  let renderer;
  try {
    renderer = new THREE.WebGLRenderer({ antialias: true });
  } catch (e) {
    document.getElementById("nowebgl").hidden = false;
    return;
  }
  renderer.setPixelRatio(window.devicePixelRatio || 1);
  holder.appendChild(renderer.domElement);
  const scene = new THREE.Scene();
  scene.background = new THREE.Color(0xf3f4f6);
  const camera = new THREE.PerspectiveCamera(40, 1, L / 500, L * 500);
  camera.up.set(0, 0, 1);
  const controls = new OrbitControls(camera, renderer.domElement);
  function home(draw = true) {
    const d = (L / Math.sin((camera.fov * Math.PI) / 360)) * 1.25; // the whole motion, a margin
    const dir = new THREE.Vector3(1.0, -1.6, 0.8).normalize();
    camera.position.copy(center).addScaledVector(dir, d);
    controls.target.copy(center);
    controls.update();
    if (draw) render();
  }
  scene.add(new THREE.HemisphereLight(0xffffff, 0x8090a0, 2.2));
  const sun = new THREE.DirectionalLight(0xffffff, 2.0);
  sun.position.set(2, -3, 5);
  scene.add(sun);

  const layers = {};
  for (const name of ["meshes", "robot", "axes", "frames", "named", "path", "points", "grid"]) {
    layers[name] = new THREE.Group();
    scene.add(layers[name]);
  }
  const pickable = [];
  function labelled(mesh, label) {
    mesh.userData.label = label;
    pickable.push(mesh);
    return mesh;
  }

  // ---- the floor: a grid in metres, and a 1 m bar ----
  const floorZ = Math.min(0, box.min.z);
  const reachXY = Math.max(Math.abs(box.min.x), Math.abs(box.max.x),
    Math.abs(box.min.y), Math.abs(box.max.y), 0.5);
  const half = Math.ceil(reachXY * 1.3);
  const cell = half <= 5 ? 0.1 : 1;
  function grid(size, divisions, color, z) {
    const g = new THREE.GridHelper(size, divisions, color, color);
    g.rotation.x = Math.PI / 2;
    g.position.z = z;
    layers.grid.add(g);
    return g;
  }
  grid(2 * half, Math.round((2 * half) / cell), 0xd5d8de, floorZ - 1e-4);
  if (cell < 1) grid(2 * half, 2 * half, 0x9aa1ad, floorZ);
  // a scale bar on the floor in front of the robot: 1 m, or the longest of 0.5, 0.2, 0.1 m
  // that is no longer than the robot's half size
  const barLength = [1, 0.5, 0.2, 0.1].find((b) => b <= L) || 0.1;
  const barY = box.min.y - 0.3 * L;
  const bar = new THREE.Mesh(new THREE.BoxGeometry(barLength, 0.02 * L, 0.004 * L),
    new THREE.MeshBasicMaterial({ color: 0x303642 }));
  bar.position.set(center.x, barY, floorZ + 0.002 * L);
  layers.grid.add(labelled(bar, `scale: ${barLength} m`));
  layers.grid.add(textSprite(`${barLength} m`,
    new THREE.Vector3(center.x, barY - 0.12 * L, floorZ + 0.05 * L), 0.1 * L));
  document.getElementById("gridnote").textContent =
    cell < 1 ? "grid: 0.1 m squares, darker lines every 1 m" : "grid: 1 m squares";

  function textSprite(text, at, height) {
    const c = document.createElement("canvas");
    c.width = 256; c.height = 96;
    const g = c.getContext("2d");
    g.fillStyle = "#303642";
    g.font = "bold 64px sans-serif";
    g.textAlign = "center"; g.textBaseline = "middle";
    g.fillText(text, 128, 48);
    const s = new THREE.Sprite(new THREE.SpriteMaterial({ map: new THREE.CanvasTexture(c) }));
    s.position.copy(at);
    s.scale.set(height * 256 / 96, height, 1);
    return s;
  }

  // ---- the robot: links as cylinders between the skeleton's points, joints, axes ----
  const palette = [0x5b6573, 0x3f7fbf, 0xe0892f, 0x4aa36b, 0xb65c9c, 0xc9b037, 0x5fa8b8,
    0xc25450];
  const unitY = new THREE.Vector3(0, 1, 0);
  const cylinder = new THREE.CylinderGeometry(1, 1, 1, 24);
  const ball = new THREE.SphereGeometry(1, 20, 12);
  const materials = palette.map((c) => new THREE.MeshLambertMaterial({ color: c }));
  const linkOf = (s) => Math.floor((s + 1) / 2); // segment s joins point s to s + 1
  const linkName = (i) => (i === 0 ? "base" : `link ${i}: ${data.links[i - 1]}`);
  const segments = [], balls = [];
  for (let s = 0; s < P - 1; s++) {
    const i = linkOf(s);
    const mesh = new THREE.Mesh(cylinder, materials[i === 0 ? 0 : 1 + ((i - 1) % 7)]);
    segments.push(labelled(mesh, () => (s === P - 2 ? `${linkName(i)} → tool point` :
      linkName(i))));
    layers.robot.add(mesh);
  }
  for (let p = 0; p < P; p++) {
    const i = linkOf(p);
    const mesh = new THREE.Mesh(ball, materials[i === 0 ? 0 : 1 + ((i - 1) % 7)]);
    mesh.scale.setScalar(r);
    balls.push(labelled(mesh, () => linkName(i)));
    layers.robot.add(mesh);
  }
  const jointMaterial = new THREE.MeshLambertMaterial({ color: 0x2b2f36 });
  const box1 = new THREE.BoxGeometry(1, 1, 1);
  const jointBodies = data.joints.map((name, i) => {
    const prismatic = data.kinds[i] === "prismatic";
    const mesh = new THREE.Mesh(prismatic ? box1 : cylinder, jointMaterial);
    if (prismatic) mesh.scale.set(2.6 * r, 4.5 * r, 2.6 * r);
    else mesh.scale.set(1.7 * r, 4.5 * r, 1.7 * r);
    layers.robot.add(mesh);
    return labelled(mesh, () => `joint ${name} (${data.kinds[i]}) = ${valueText(i)}`);
  });
  const arrows = data.joints.map((name, i) => {
    const a = arrow(0xd4a017, 0.22 * L, 0.35 * r);
    layers.axes.add(a);
    a.children.forEach((m) => labelled(m, () => `axis of joint ${name} (positive ${name})`));
    return a;
  });
  const toolBall = labelled(new THREE.Mesh(ball, new THREE.MeshLambertMaterial({
    color: 0xd62f2f })), () => `tool point ${fmtPoint(point(current, P - 1))} m`);
  toolBall.scale.setScalar(0.9 * r);
  layers.path.add(toolBall);

  // ---- meshes: each in its link's frame (link 0: the base), placed as the data says ----
  const identity = new THREE.Matrix4();
  const meshObjects = meshData.map((m, j) => {
    const geometry = new THREE.BufferGeometry();
    geometry.setAttribute("position", new THREE.BufferAttribute(m.vertices, 3));
    geometry.setIndex(new THREE.BufferAttribute(m.faces, 1));
    geometry.computeVertexNormals();
    const colour = palette[m.link === 0 ? 0 : 1 + ((m.link - 1) % 7)];
    const mesh = new THREE.Mesh(geometry, new THREE.MeshLambertMaterial({
      color: colour, side: THREE.DoubleSide }));
    mesh.matrixAutoUpdate = false;
    mesh.userData.placement = frame34(m.placement, 0);
    layers.meshes.add(labelled(mesh, () => `${linkName(m.link)} (mesh of ${m.part})`));
    return mesh;
  });
  const hasMeshes = meshObjects.length > 0;

  // ---- points: a workspace's targets, coloured by their value (a legend in the panel) ----
  const ramp = [[0.050, 0.030, 0.528], [0.494, 0.012, 0.658], [0.798, 0.280, 0.470],
    [0.973, 0.585, 0.254], [0.940, 0.975, 0.131]]; // plasma, as the report's figure
  function colourOf(x) {
    if (!Number.isFinite(x)) return [0.62, 0.64, 0.68];
    const span = cloud.hi - cloud.lo;
    const u = span > 0 ? Math.min(Math.max((x - cloud.lo) / span, 0), 1) * (ramp.length - 1) : 0;
    const i = Math.min(Math.floor(u), ramp.length - 2), w = u - i;
    return ramp[i].map((c, k) => c + w * (ramp[i + 1][k] - c));
  }
  if (cloud) {
    const M = cloudValues.length;
    const xyz = new Float32Array(M * 3), rgb = new Float32Array(M * 3);
    for (let i = 0; i < M; i++) {
      xyz.set([cloudXYZ[3 * i], cloudXYZ[3 * i + 1], cloudXYZ[3 * i + 2]], 3 * i);
      rgb.set(colourOf(cloudValues[i]), 3 * i);
    }
    const geometry = new THREE.BufferGeometry();
    geometry.setAttribute("position", new THREE.BufferAttribute(xyz, 3));
    geometry.setAttribute("color", new THREE.BufferAttribute(rgb, 3));
    const dots = new THREE.Points(geometry, new THREE.PointsMaterial({
      size: 2.5 * r, vertexColors: true, sizeAttenuation: true }));
    dots.userData.label = (hit) => {
      const i = hit.index, x = cloudValues[i];
      const name = cloud.names[i] ? `${cloud.names[i]} ` : "";
      return `${name}(${fmtPoint([cloudXYZ[3 * i], cloudXYZ[3 * i + 1], cloudXYZ[3 * i + 2]])})` +
        ` m: ${Number.isFinite(x) ? `${x.toPrecision(4)}` : "none"}`;
    };
    pickable.push(dots);
    layers.points.add(dots);
    document.getElementById("legend").hidden = false;
    document.getElementById("legend-title").textContent = cloud.label;
    document.getElementById("legend-lo").textContent = cloud.lo.toPrecision(4);
    document.getElementById("legend-hi").textContent = cloud.hi.toPrecision(4);
    const none = Array.from(cloudValues).filter((x) => !Number.isFinite(x)).length;
    document.getElementById("legend-none").textContent =
      `${M} points` + (none ? `; grey: ${none} without a value` : "");
    const bar = document.getElementById("legend-bar").getContext("2d");
    for (let px = 0; px < 240; px++) {
      const c = colourOf(cloud.lo + ((cloud.hi - cloud.lo) * px) / 239);
      bar.fillStyle = `rgb(${c.map((x) => Math.round(255 * x)).join(",")})`;
      bar.fillRect(px, 0, 1, 14);
    }
  }

  function arrow(color, length, radius) {
    const g = new THREE.Group();
    const m = new THREE.MeshLambertMaterial({ color });
    const shaft = new THREE.Mesh(cylinder, m);
    shaft.scale.set(radius, 0.8 * length, radius);
    shaft.position.y = 0.4 * length;
    const head = new THREE.Mesh(new THREE.ConeGeometry(2.4 * radius, 0.2 * length, 16), m);
    head.position.y = 0.9 * length;
    g.add(shaft, head);
    return g;
  }

  // ---- frames: RGB triads (x red, y green, z blue) ----
  const triadColours = [0xe03131, 0x2f9e44, 0x1c7ed6];
  function triad(length, label) {
    const g = new THREE.Group();
    g.matrixAutoUpdate = false;
    const rad = Math.max(0.12 * r, length * 0.03);
    const dirs = [[0, 0, -Math.PI / 2], [0, 0, 0], [Math.PI / 2, 0, 0]];
    for (let c = 0; c < 3; c++) {
      const m = new THREE.Mesh(cylinder, new THREE.MeshBasicMaterial({ color: triadColours[c] }));
      m.scale.set(rad, length, rad);
      m.rotation.set(...dirs[c]);
      m.position.set(c === 0 ? length / 2 : 0, c === 1 ? length / 2 : 0, c === 2 ? length / 2 : 0);
      g.add(labelled(m, label));
    }
    return g;
  }
  const baseTriad = triad(0.16 * L, () => "base frame O0");
  baseTriad.matrix.identity();
  layers.frames.add(baseTriad);
  const linkTriads = data.links.map((name, i) => {
    const g = triad(0.12 * L, () => `frame O${i + 1} of link ${name}`);
    layers.frames.add(g);
    return g;
  });
  const toolTriad = triad(0.16 * L, () => "tool frame");
  layers.frames.add(toolTriad);
  const namedTriads = data.named.map((name) => {
    const g = triad(0.08 * L, () => `frame ${name}`);
    layers.named.add(g);
    return g;
  });

  // ---- the tool's path ----
  let pathLine = null;
  if (hasMotion) {
    const xyz = new Float32Array(N * 3);
    for (let k = 0; k < N; k++) xyz.set(point(k, P - 1), 3 * k);
    const geometry = new THREE.BufferGeometry();
    geometry.setAttribute("position", new THREE.BufferAttribute(xyz, 3));
    layers.path.add(new THREE.Line(geometry, new THREE.LineBasicMaterial({
      color: 0xd62f2f, transparent: true, opacity: 0.25 })));
    const traced = new THREE.BufferGeometry();
    traced.setAttribute("position", new THREE.BufferAttribute(xyz, 3));
    pathLine = new THREE.Line(traced, new THREE.LineBasicMaterial({ color: 0xd62f2f }));
    layers.path.add(pathLine);
  }

  // ---- a pose: sample k ----
  let current = 0;
  const a3 = new THREE.Vector3(), b3 = new THREE.Vector3(), d3 = new THREE.Vector3();
  function pose(k) {
    current = k;
    for (let s = 0; s < P - 1; s++) {
      a3.fromArray(point(k, s)); b3.fromArray(point(k, s + 1));
      d3.subVectors(b3, a3);
      const len = d3.length();
      const mesh = segments[s];
      mesh.visible = len > 1e-9;
      if (!mesh.visible) continue;
      mesh.position.addVectors(a3, b3).multiplyScalar(0.5);
      mesh.quaternion.setFromUnitVectors(unitY, d3.divideScalar(len));
      mesh.scale.set(r, len, r);
    }
    for (let p = 0; p < P; p++) balls[p].position.fromArray(point(k, p));
    for (let i = 0; i < n; i++) {
      const at = point(k, 2 * i + 1);
      d3.fromArray(axis(k, i));
      for (const obj of [jointBodies[i], arrows[i]]) {
        obj.position.fromArray(at);
        obj.quaternion.setFromUnitVectors(unitY, d3);
      }
      linkTriads[i].matrix.copy(frame34(LF, (k * n + i) * 12));
    }
    toolTriad.matrix.copy(frame34(TF, k * 12));
    toolBall.position.fromArray(point(k, P - 1));
    for (let j = 0; j < K; j++) namedTriads[j].matrix.copy(frame34(NF, (k * K + j) * 12));
    meshObjects.forEach((mesh, j) => {
      const link = meshData[j].link;
      const frame = link === 0 ? identity : frame34(LF, (k * n + link - 1) * 12);
      mesh.matrix.multiplyMatrices(frame, mesh.userData.placement);
    });
    if (pathLine) pathLine.geometry.setDrawRange(0, k + 1);
    showValues(k);
  }

  // ---- the panel: time, joint values, controls ----
  const unit = (i) => (data.kinds[i] === "prismatic" ? "m" : "rad");
  function valueText(i, k = current) {
    const x = Q[k * n + i];
    return data.kinds[i] === "prismatic" ? `${x.toFixed(4)} m` :
      `${x.toFixed(4)} rad (${((x * 180) / Math.PI).toFixed(1)}°)`;
  }
  const fmtPoint = (p) => `(${p.map((x) => x.toFixed(4)).join(", ")})`;
  const table = document.getElementById("values");
  const cells = data.joints.map((name, i) => {
    const row = table.insertRow();
    row.insertCell().textContent = name;
    const cell = row.insertCell();
    row.insertCell().textContent = unit(i);
    return cell;
  });
  const toolRow = table.insertRow();
  toolRow.insertCell().textContent = "tool";
  const toolCell = toolRow.insertCell();
  toolRow.insertCell().textContent = "m";
  const clock = document.getElementById("clock");
  const slider = document.getElementById("slider");
  function showValues(k) {
    cells.forEach((cell, i) => { cell.textContent = Q[k * n + i].toFixed(4); });
    toolCell.textContent = fmtPoint(point(k, P - 1));
    if (hasMotion) {
      clock.textContent = `t = ${T[k].toFixed(3)} s of ${T[N - 1].toFixed(3)} s`;
      slider.value = String(k);
    }
  }

  let playing = false, simTime = T[0], last = null;
  const button = document.getElementById("play");
  const speed = document.getElementById("speed");
  function setTime(t) {
    simTime = Math.min(Math.max(t, T[0]), T[N - 1]);
    pose(indexAt(simTime));
    render();
  }
  function step(now) {
    if (!playing) return;
    if (last !== null) simTime += ((now - last) / 1000) * Number(speed.value);
    last = now;
    if (simTime >= T[N - 1]) {
      setTime(T[N - 1]);
      stop();
      return;
    }
    setTime(simTime);
    requestAnimationFrame(step);
  }
  function stop() {
    playing = false;
    button.textContent = "▶ play";
    history.replaceState(null, "", `#t=${T[current]}`);
  }
  if (hasMotion) {
    document.getElementById("motion").hidden = false;
    slider.max = String(N - 1);
    slider.addEventListener("input", () => {
      if (playing) stop();
      setTime(T[Number(slider.value)]);
      history.replaceState(null, "", `#t=${T[current]}`);
    });
    button.addEventListener("click", () => {
      if (playing) { stop(); return; }
      if (current === N - 1) setTime(T[0]);
      playing = true; last = null;
      button.textContent = "❚❚ pause";
      requestAnimationFrame(step);
    });
  }
  if (!hasMeshes) document.getElementById("show-meshes").parentElement.hidden = true;
  if (!cloud) document.getElementById("show-points").parentElement.hidden = true;
  if (hasMeshes) { // the meshes are the links: the shapes only on demand
    layers.robot.visible = false;
    document.getElementById("show-robot").checked = false;
  }
  for (const name of Object.keys(layers)) {
    const box = document.getElementById(`show-${name}`);
    if (!box) continue;
    box.addEventListener("change", () => { layers[name].visible = box.checked; render(); });
  }
  document.getElementById("home").addEventListener("click", () => home());

  // ---- labels on hover ----
  const tip = document.getElementById("tip");
  const ray = new THREE.Raycaster();
  ray.params.Points.threshold = r;
  const mouse = new THREE.Vector2();
  renderer.domElement.addEventListener("pointermove", (event) => {
    const rect = renderer.domElement.getBoundingClientRect();
    mouse.set(((event.clientX - rect.left) / rect.width) * 2 - 1,
      -((event.clientY - rect.top) / rect.height) * 2 + 1);
    ray.setFromCamera(mouse, camera);
    const hit = ray.intersectObjects(pickable.filter(visible), false)[0];
    if (!hit) { tip.hidden = true; return; }
    const label = hit.object.userData.label;
    tip.textContent = typeof label === "function" ? label(hit) : label;
    tip.style.left = `${event.clientX - rect.left + 14}px`;
    tip.style.top = `${event.clientY - rect.top + 10}px`;
    tip.hidden = false;
  });
  renderer.domElement.addEventListener("pointerleave", () => { tip.hidden = true; });
  function visible(obj) {
    for (let o = obj; o; o = o.parent) if (!o.visible) return false;
    return true;
  }

  let started = false;
  function render() { if (started) renderer.render(scene, camera); }
  function resize() {
    const w = holder.clientWidth, h = holder.clientHeight;
    renderer.setSize(w, h);
    camera.aspect = w / Math.max(h, 1);
    camera.updateProjectionMatrix();
    render();
  }
  controls.addEventListener("change", render);
  window.addEventListener("resize", resize);

  function fromHash() {
    const m = /(?:^#|&)t=([^&]*)/.exec(location.hash);
    const t = m ? Number.parseFloat(m[1]) : NaN;
    return Number.isFinite(t) ? t : T[0];
  }
  window.addEventListener("hashchange", () => { if (!playing) setTime(fromHash()); });

  home(false);
  pose(indexAt(fromHash()));
  simTime = T[current];
  started = true;
  resize(); // the first drawing

  const at = (t) => indexAt(t === undefined ? T[current] : t);
  window.robomodelView = {
    samples: N,
    times: () => Array.from(T),
    time: () => T[current],
    index: at,
    setTime,
    jointOrigins: (t) => jointOrigins(at(t)),
    linkOrigins: (t) => linkOrigins(at(t)),
    jointAxes: (t) => Array.from({ length: n }, (_, i) => axis(at(t), i)),
    toolPoint: (t) => point(at(t), P - 1),
    q: (t) => Array.from(Q.subarray(at(t) * n, at(t) * n + n)),
    setVisible: (name, on) => { layers[name].visible = on; render(); },
    meshes: meshData.length,
    meshTriangles: meshData.reduce((a, m) => a + m.faces.length / 3, 0),
    // where mesh j is placed at the time shown: its 4x4 in O_0, row-major
    meshMatrix: (j) => { const e = meshObjects[j].matrix.elements;
      return [0, 1, 2, 3].map((i) => [e[i], e[i + 4], e[i + 8], e[i + 12]]); },
    points: cloudValues.length,
    pointColour: (i) => colourOf(cloudValues[i]),
    // where a point of O_0 (m) is drawn, in CSS pixels of the page
    screenPoint: (p) => {
      const s = new THREE.Vector3(...p).project(camera);
      const rect = renderer.domElement.getBoundingClientRect();
      return [rect.left + ((s.x + 1) / 2) * rect.width, rect.top + ((1 - s.y) / 2) * rect.height];
    },
    render,
    ready: true,
    openedMs: performance.now(),
  };
  document.body.dataset.ready = "true";
  // the first picture is on the screen when the frame after the first drawing begins
  requestAnimationFrame(() => requestAnimationFrame(() => {
    window.robomodelView.drawnMs = performance.now();
  }));
})();
