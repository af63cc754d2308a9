// phocp's browser view of a result: the scene description and motion written by
// phocp/outputs/viewer.py (the JSON in #phocp-data), drawn with three.js (the global THREE that
// three.min.js defines). The world is z-up, as in phocp. The URL hash "#t=0.25" shows
// t = 0.25 s, paused (it sets the other controls too: see fromHash); <html data-status> is
// "ready" once the scene is drawn (the page's first script turns it to "error: ..." on any
// error).
"use strict";
(function () {
  const D = JSON.parse(document.getElementById("phocp-data").textContent);
  const T = D.t, N = T.length;
  const PALETTE = [0x1f77b4, 0xff7f0e, 0x2ca02c, 0xd62728, 0x9467bd, 0x8c564b, 0xe377c2,
                   0x7f7f7f, 0xbcbd22, 0x17becf];

  // -- renderer, camera, lights, world axes and ground grid ---------------------------
  const view = document.getElementById("view");
  const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
  renderer.setPixelRatio(window.devicePixelRatio || 1);
  view.appendChild(renderer.domElement);
  const scene = new THREE.Scene();
  scene.background = new THREE.Color(0xf4f5f7);
  const c = new THREE.Vector3(...D.centre), h = D.half;
  const camera = new THREE.PerspectiveCamera(40, 1, h * 0.01, h * 200);
  camera.up.set(0, 0, 1);
  camera.position.copy(c).add(new THREE.Vector3(1.6 * h, -2.2 * h, 1.2 * h));
  const controls = new THREE.OrbitControls(camera, renderer.domElement);
  controls.target.copy(c);
  controls.update();
  scene.add(new THREE.HemisphereLight(0xffffff, 0x8090a0, 2.0));
  const sun = new THREE.DirectionalLight(0xffffff, 1.6);
  sun.position.set(1, -2, 3);
  scene.add(sun);
  const axes = new THREE.AxesHelper(1.2 * h);
  scene.add(axes);
  const g = D.grid;
  const grid = new THREE.GridHelper(g.cells * g.step, g.cells, 0x9098a0, 0xc8ccd0);
  grid.rotation.x = Math.PI / 2;   // three's grid lies in its xz plane; phocp's ground is xy
  grid.position.set(...g.centre);
  scene.add(grid);

  // -- bodies: a group per body, its solids placed in it by their pose in the body frame --
  const unitCylinder = new THREE.CylinderGeometry(0.5, 0.5, 1, 24).rotateX(Math.PI / 2);
  const unitSphere = new THREE.SphereGeometry(0.5, 24, 16);
  const unitBox = new THREE.BoxGeometry(1, 1, 1);
  const thin = 0.004 * h;
  function solidMesh(s, material) {
    const size = s.size.slice();
    let geometry = unitBox;
    if (s.kind === "cylinder") geometry = unitCylinder;
    else if (s.kind === "ellipsoid") geometry = unitSphere;
    else if (s.kind === "rod") { geometry = unitCylinder; size[0] = size[1] = 2 * thin; }
    else if (s.kind === "point") { geometry = unitSphere; size[0] = size[1] = size[2] = 6 * thin; }
    const mesh = new THREE.Mesh(geometry, material);
    const H = new THREE.Matrix4().fromArray(s.pose).transpose();   // row-major from numpy
    H.multiply(new THREE.Matrix4().makeScale(...size.map((v) => Math.max(v, thin))));
    mesh.matrixAutoUpdate = false;
    mesh.matrix.copy(H);
    return mesh;
  }
  D.bodies.forEach((b) => {   // stored frame by frame as differences: sum them up
    for (let k = 7; k < b.motion.length; k++) b.motion[k] += b.motion[k - 7];
  });
  const bodies = D.bodies.map((b, n) => {
    const group = new THREE.Group();
    const material = new THREE.MeshStandardMaterial({ color: PALETTE[n % 10], roughness: 0.6,
                                                      metalness: 0.0, side: THREE.DoubleSide });
    b.solids.forEach((s) => group.add(solidMesh(s, material)));
    scene.add(group);
    return { group, motion: b.motion, tip: b.tip && new THREE.Vector3(...b.tip), trail: null };
  });

  // -- wing-tip trails: the tip's world path over the last D.trail_s seconds ----------------
  bodies.filter((b) => b.tip).forEach((b) => {
    const geometry = new THREE.BufferGeometry();
    geometry.setAttribute("position", new THREE.BufferAttribute(new Float32Array(3 * N), 3));
    b.trail = new THREE.Line(geometry, new THREE.LineBasicMaterial({ color: 0x404040 }));
    b.trail.frustumCulled = false;
    scene.add(b.trail);
    const p = new THREE.Vector3(), q = new THREE.Quaternion(), at = geometry.attributes.position;
    for (let k = 0; k < N; k++) {
      frame(b.motion, k, p, q);
      const w = b.tip.clone().applyQuaternion(q).add(p);
      at.setXYZ(k, w.x, w.y, w.z);
    }
  });

  // -- wrench arrows: force and moment, in the world, at the body frame's origin -----------
  const COLORS = { joint: { force: 0xd62728, moment: 0x9467bd },
                   air: { force: 0x1a9e77, moment: 0xe6ab02 } };
  const arrows = D.arrows.map((a) => {
    const color = COLORS[a.source][a.part];
    const arrow = new THREE.ArrowHelper(new THREE.Vector3(1, 0, 0), new THREE.Vector3(), 1, color);
    scene.add(arrow);
    return { arrow, body: bodies[a.body], v: a.v, scale: a.scale };
  });

  // -- sampling the motion at any time ---------------------------------------------------
  function frame(m, k, p, q) {   // position and attitude of frame k (quantised ints)
    const o = 7 * k, s = D.pos_step, r = 1 / D.quat_step;
    p.set(m[o] * s, m[o + 1] * s, m[o + 2] * s);
    q.set(m[o + 3] * r, m[o + 4] * r, m[o + 5] * r, m[o + 6] * r).normalize();
  }
  function locate(t) {   // the frame at or before t, and the fraction to the next
    let lo = 0, hi = N - 1;
    if (t <= T[0]) return [0, 0];
    if (t >= T[hi]) return [hi, 0];
    while (hi - lo > 1) { const mid = (lo + hi) >> 1; if (T[mid] <= t) lo = mid; else hi = mid; }
    return [lo, (t - T[lo]) / (T[hi] - T[lo])];
  }
  const p0 = new THREE.Vector3(), p1 = new THREE.Vector3();
  const q0 = new THREE.Quaternion(), q1 = new THREE.Quaternion();
  const followed = new THREE.Vector3();   // where the camera last saw the parent: at first,
  frame(bodies[D.root].motion, 0, followed, q0);   // at t = 0, where D.centre frames the view
  function place(t) {
    const [k, f] = locate(t), k1 = Math.min(k + 1, N - 1);
    bodies.forEach((b, n) => {
      frame(b.motion, k, p0, q0);
      frame(b.motion, k1, p1, q1);
      b.group.position.copy(p0).lerp(p1, f);
      b.group.quaternion.copy(q0).slerp(q1, f);
      if (b.trail) {
        const first = Math.max(0, k - Math.round(D.trail_s / D.dt));
        b.trail.geometry.setDrawRange(first, k + 1 - first);
        b.trail.visible = ui.trails.checked;
      }
    });
    arrows.forEach((a) => {
      const v = p0.set(a.v[3 * k], a.v[3 * k + 1], a.v[3 * k + 2])
        .lerp(p1.set(a.v[3 * k1], a.v[3 * k1 + 1], a.v[3 * k1 + 2]), f)
        .multiplyScalar(a.scale * parseFloat(ui.gain.value));
      const length = v.length();
      a.arrow.visible = ui.arrows.checked && length > 1e-6 * h;
      a.arrow.position.copy(a.body.group.position);
      if (length > 0) a.arrow.setDirection(v.divideScalar(length));
      a.arrow.setLength(Math.max(length, 1e-6 * h), 0.2 * Math.min(length, 0.3 * h), 0.1 * Math.min(length, 0.3 * h));
    });
    const root = bodies[D.root].group.position;
    if (ui.follow.checked) {   // keep the camera's offset from the parent
      const d = root.clone().sub(followed);
      camera.position.add(d);
      controls.target.add(d);
    }
    followed.copy(root);
    ui.slider.value = String(t);
    ui.clock.textContent = `t = ${t.toFixed(3)} s`;
  }

  // -- controls: play/pause, time, speed, follow, trails, arrows and their gain -------------
  const ui = {};
  ["play", "slider", "clock", "speed", "follow", "trails", "arrows", "legend", "gain"].forEach(
    (id) => { ui[id] = document.getElementById(id); });
  ui.slider.min = String(T[0]);
  ui.slider.max = String(T[N - 1]);
  ui.slider.step = String((T[N - 1] - T[0]) / Math.max(1000, N) || 1);
  if (!D.arrows.length) ui.arrows.parentElement.style.display = "none";
  const css = (n) => "#" + n.toString(16).padStart(6, "0");
  ui.legend.innerHTML = Object.keys(COLORS).filter((s) => D.arrows.some((a) => a.source === s))
    .map((s) => `${s}: <b style="color:${css(COLORS[s].force)}">force</b> ` +
                `<b style="color:${css(COLORS[s].moment)}">moment</b>`).join(", ");
  let t = T[0], playing = true, last = null;
  function setPlaying(on) { playing = on; ui.play.textContent = on ? "pause" : "play"; last = null; }
  ui.play.addEventListener("click", () => setPlaying(!playing));
  ui.slider.addEventListener("input", () => { setPlaying(false); t = parseFloat(ui.slider.value); place(t); });
  function fromHash() {   // #t=0.25&speed=0.5&gain=5&follow=1&trails=0&arrows=1
    const h = new URLSearchParams(window.location.hash.slice(1));
    if (h.has("t")) { setPlaying(false); t = Math.min(Math.max(parseFloat(h.get("t")), T[0]), T[N - 1]); }
    ["speed", "gain"].forEach((k) => { if (h.has(k)) ui[k].value = h.get(k); });
    ["follow", "trails", "arrows"].forEach((k) => { if (h.has(k)) ui[k].checked = h.get(k) === "1"; });
  }
  window.addEventListener("hashchange", () => { fromHash(); place(t); });
  fromHash();
  window.addEventListener("resize", resize);
  function resize() {
    const w = view.clientWidth, ht = view.clientHeight;
    renderer.setSize(w, ht);
    camera.aspect = w / ht;
    camera.updateProjectionMatrix();
  }
  resize();
  function tick(now) {
    if (playing) {
      if (last !== null) {
        t += (now - last) / 1000 * parseFloat(ui.speed.value);
        if (t > T[N - 1]) t = T[0] + (t - T[N - 1]) % Math.max(T[N - 1] - T[0], 1e-9);
      }
      last = now;
    }
    place(t);
    controls.update();
    renderer.render(scene, camera);
    requestAnimationFrame(tick);
  }
  place(t);
  renderer.render(scene, camera);
  const page = document.documentElement.dataset;
  if (page.status === "loading") page.status = "ready";
  requestAnimationFrame(tick);
})();
