// dsp's map viewer: draws the page data that dsp::io::write_html embeds (the format and the test
// contract are in include/dsp/io/html.hpp) with three.js (the global THREE of its classic build).
// World units are cells: cell (x, y, z) spans [x, x+1) x [y, y+1) x [z, z+1); the scale bar turns
// them into metres. Frames are drawn on demand (after input or a change), not continuously.
(function () {
  'use strict';

  const body = document.body;
  const $ = (id) => document.getElementById(id);

  function fail(message) {
    body.dataset.dspError = message;
    $('dsp-error').textContent = 'dsp: ' + message;
  }

  let data;
  try {
    data = JSON.parse($('dsp-data').textContent);
  } catch (e) {
    fail('the page data cannot be read: ' + e.message);
    return;
  }
  if (typeof THREE === 'undefined') {
    fail('three.js did not load');
    return;
  }

  // ---- the page data ---------------------------------------------------------------------------

  function bytes(b64) {
    const s = atob(b64);
    const out = new Uint8Array(s.length);
    for (let i = 0; i < s.length; ++i) out[i] = s.charCodeAt(i);
    return out;
  }

  // Sorted indices written as LEB128 varints of their differences, and one byte per index.
  function changes(c) {
    const raw = bytes(c.idx);
    const idx = new Float64Array(c.n);  // exact to 2^53: a block index may pass 2^32
    let p = 0;
    let previous = 0;
    for (let k = 0; k < c.n; ++k) {
      let v = 0;
      let scale = 1;
      let b;
      do {
        b = raw[p++];
        v += (b & 0x7f) * scale;
        scale *= 128;
      } while (b & 0x80);
      previous += v;
      idx[k] = previous;
    }
    return { idx: idx, val: bytes(c.val) };
  }

  function points(path) {
    const raw = bytes(path.points);
    return new Float32Array(raw.buffer, 0, path.n * 3);
  }

  const [sx, sy, sz] = data.size;
  const threeD = data.three_d;
  const res = data.resolution;
  const stages = data.stages;
  const layerNames = ['occupied', 'risk', 'unknown', 'blocked'];
  const diffs = {};
  for (const name of layerNames) diffs[name] = stages.map((s) => changes(s[name]));
  const changedCells = stages.map((s) => changes(s.changed));
  const paths = data.paths.map((p) => Object.assign({}, p, { xyz: points(p) }));
  const diag = Math.hypot(sx, sy, threeD ? sz : 0);
  const flipY = (y) => (data.flip_y ? sy - y : y);

  // ---- colours ---------------------------------------------------------------------------------

  function rgb(hex) {
    const v = parseInt(hex.slice(1), 16);
    return [(v >> 16) & 255, (v >> 8) & 255, v & 255];
  }
  const C = {};
  for (const [k, v] of Object.entries(data.colours)) C[k] = Array.isArray(v) ? v.map(rgb) : rgb(v);
  const lerp = (a, b, t) => [0, 1, 2].map((i) => a[i] + (b[i] - a[i]) * t);
  const heightRgb = (t) => lerp(C.height_low, C.height_high, Math.min(1, Math.max(0, t)));
  const riskRgb = (t) =>
    t < 0.5 ? lerp(C.risk_low, C.risk_mid, t / 0.5) : lerp(C.risk_mid, C.risk_high, (t - 0.5) / 0.5);
  const css = (c) => `rgb(${c.map(Math.round).join(',')})`;
  const colour = new THREE.Color();
  function setColour(c) {
    return colour.setRGB(c[0] / 255, c[1] / 255, c[2] / 255, THREE.SRGBColorSpace);
  }

  // ---- renderer, scene, camera -----------------------------------------------------------------

  let renderer;
  try {
    renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
  } catch (e) {
    fail('WebGL is not available in this browser (' + e.message + ')');
    return;
  }
  renderer.setPixelRatio(window.devicePixelRatio || 1);
  renderer.setSize(window.innerWidth, window.innerHeight);
  $('dsp-view').appendChild(renderer.domElement);

  const scene = new THREE.Scene();
  scene.background = new THREE.Color(0xe8ecf1);
  scene.add(new THREE.HemisphereLight(0xffffff, 0x6a6f7a, 1.25));
  const sun = new THREE.DirectionalLight(0xffffff, 1.1);
  sun.position.set(-0.45, -0.7, 1.0);
  scene.add(sun);
  scene.add(sun.target);

  const centre = new THREE.Vector3(sx / 2, sy / 2, threeD ? sz / 2 : 0.5);
  const camera = new THREE.OrthographicCamera(-1, 1, 1, -1, 0.1, diag * 20 + 100);
  const view = { target: centre.clone(), azimuth: 0, elevation: 0, zoom: 1 };
  const halfHeight = diag * 0.55 + 1;  // frustum half height at zoom 1, cells

  function place() {
    const aspect = window.innerWidth / Math.max(1, window.innerHeight);
    camera.top = halfHeight;
    camera.bottom = -halfHeight;
    camera.right = halfHeight * aspect;
    camera.left = -halfHeight * aspect;
    camera.zoom = view.zoom;
    const ce = Math.cos(view.elevation);
    const se = Math.sin(view.elevation);
    const ca = Math.cos(view.azimuth);
    const sa = Math.sin(view.azimuth);
    const dist = diag * 8 + 50;
    camera.position.set(
      view.target.x + dist * ce * ca,
      view.target.y + dist * ce * sa,
      view.target.z + dist * se,
    );
    // The screen's up: perpendicular to the view, defined even looking straight down.
    camera.up.set(-se * ca, -se * sa, ce);
    camera.lookAt(view.target);
    camera.updateProjectionMatrix();
    camera.updateMatrixWorld();
  }

  // What the first view looks at: the box of the occupied cubes and the paths (the whole map when
  // it has neither), in page coordinates.
  const content = { lo: new THREE.Vector3(0, 0, 0), hi: new THREE.Vector3(sx, sy, threeD ? sz : 1) };
  // The height ramp spans the occupied cubes' heights (measureContent), not the whole map's.
  const heights = { lo: 0, hi: threeD ? sz : 1 };
  function measureContent() {
    const lo = new THREE.Vector3(Infinity, Infinity, Infinity);
    const hi = new THREE.Vector3(-Infinity, -Infinity, -Infinity);
    const info = data.layers.occupied;
    const [nx, ny] = info.dims;
    const b = info.block;
    const bz = threeD ? b : 1;
    for (const index of state.occupied.keys()) {
      const i = index % nx;
      const j = Math.floor(index / nx) % ny;
      const k = Math.floor(index / (nx * ny));
      const y0 = flipY(j * b);
      const y1 = flipY(Math.min(sy, (j + 1) * b));
      lo.min(new THREE.Vector3(i * b, Math.min(y0, y1), k * bz));
      hi.max(new THREE.Vector3(Math.min(sx, (i + 1) * b), Math.max(y0, y1), threeD ? Math.min(sz, (k + 1) * bz) : 1));
    }
    if (lo.x <= hi.x) {
      heights.lo = lo.z;
      heights.hi = Math.max(lo.z + 1, hi.z);
    }
    for (const p of paths) {
      if (!shownAtStage(p)) continue;
      for (let i = 0; i < pointsShown(p); ++i) {
        const v = pointAt(p.xyz, i);
        lo.min(v);
        hi.max(v);
      }
    }
    if (lo.x <= hi.x) {
      content.lo.copy(lo);
      content.hi.copy(hi);
    }
    // Paths as thick as a small share of what is looked at, with room around them.
    radius = Math.max(0.15, Math.min(diag / 300, content.lo.distanceTo(content.hi) / 160));
    content.lo.subScalar(radius * 3);
    content.hi.addScalar(radius * 3);
  }

  // Zoom so that the content's box fills the window (less the panels' margins) in the current
  // direction.
  function fit() {
    const middle = content.lo.clone().add(content.hi).multiplyScalar(0.5);
    view.zoom = 1;
    view.target.copy(middle);
    place();
    const right = new THREE.Vector3().setFromMatrixColumn(camera.matrixWorld, 0);
    const up = new THREE.Vector3().setFromMatrixColumn(camera.matrixWorld, 1);
    let maxRight = 1e-6;
    let maxUp = 1e-6;
    for (const x of [content.lo.x, content.hi.x]) {
      for (const y of [content.lo.y, content.hi.y]) {
        for (const z of [content.lo.z, content.hi.z]) {
          const d = new THREE.Vector3(x, y, z).sub(middle);
          maxRight = Math.max(maxRight, Math.abs(d.dot(right)));
          maxUp = Math.max(maxUp, Math.abs(d.dot(up)));
        }
      }
    }
    view.zoom = 0.85 * Math.min(camera.right / maxRight, camera.top / maxUp);
    place();
  }

  const DEG = Math.PI / 180;
  function setView(name) {
    if (name === 'top' || (name === 'reset' && !threeD)) {
      view.azimuth = -90 * DEG;
      view.elevation = 90 * DEG;
    } else if (name === 'side') {
      view.azimuth = -90 * DEG;
      view.elevation = 0;
    } else {
      view.azimuth = -125 * DEG;
      view.elevation = 38 * DEG;
    }
    fit();
    requestRender();
  }

  // ---- the map's layers: instanced cubes -------------------------------------------------------

  // Each layer's drawn blocks at the current stage: index -> value.
  const state = {};
  let currentStage = -1;
  function stateAt(k) {
    if (k < currentStage) currentStage = -1;
    if (currentStage < 0) {
      for (const name of layerNames) state[name] = new Map();
      currentStage = -1;
    }
    for (let s = currentStage + 1; s <= k; ++s) {
      for (const name of layerNames) {
        const d = diffs[name][s];
        const m = state[name];
        for (let i = 0; i < d.idx.length; ++i) {
          if (d.val[i] === 0) m.delete(d.idx[i]);
          else m.set(d.idx[i], d.val[i]);
        }
      }
    }
    currentStage = k;
  }
  // The most blocks a layer has at any stage: the size of its instance buffer.
  const capacity = { occupied: 1, risk: 1, unknown: 1, blocked: 1 };
  for (let s = 0; s < stages.length; ++s) {
    stateAt(s);
    for (const name of layerNames) capacity[name] = Math.max(capacity[name], state[name].size);
  }
  let changedCapacity = 1;
  for (const c of changedCells) changedCapacity = Math.max(changedCapacity, c.idx.length);

  const box = new THREE.BoxGeometry(1, 1, 1);
  box.translate(0.5, 0.5, 0.5);  // a unit cube over [0, 1]^3: scaled and moved to a block
  const materials = {
    occupied: new THREE.MeshLambertMaterial(),
    risk: new THREE.MeshBasicMaterial({ transparent: true, opacity: threeD ? 0.28 : 0.75, depthWrite: false }),
    unknown: new THREE.MeshLambertMaterial({ transparent: true, opacity: threeD ? 0.3 : 0.6, depthWrite: false }),
    blocked: new THREE.MeshLambertMaterial({ transparent: true, opacity: threeD ? 0.35 : 0.85, depthWrite: false }),
    changed: new THREE.MeshLambertMaterial({ transparent: true, opacity: 0.85 }),
  };
  const meshes = {};
  for (const name of layerNames) {
    meshes[name] = new THREE.InstancedMesh(box, materials[name], capacity[name]);
    meshes[name].count = 0;
    meshes[name].frustumCulled = false;
    scene.add(meshes[name]);
  }
  meshes.changed = new THREE.InstancedMesh(box, materials.changed, changedCapacity);
  meshes.changed.count = 0;
  meshes.changed.frustumCulled = false;
  scene.add(meshes.changed);
  meshes.risk.renderOrder = 2;
  meshes.unknown.renderOrder = 1;
  meshes.blocked.renderOrder = 3;

  const matrix = new THREE.Matrix4();
  // Fills `mesh` with boxes: for each, its cell-unit minimum corner, size and colour.
  function setBox(mesh, n, x0, y0, z0, ex, ey, ez, c) {
    // flip_y mirrors y: the box [y0, y0 + ey) becomes [sy - y0 - ey, sy - y0).
    const y = data.flip_y ? sy - y0 - ey : y0;
    matrix.makeScale(ex, ey, ez);
    matrix.setPosition(x0, y, z0);
    mesh.setMatrixAt(n, matrix);
    mesh.setColorAt(n, setColour(c));
  }

  const controls = {
    occupied: $('dsp-toggle-occupied'),
    risk: $('dsp-toggle-risk'),
    unknown: $('dsp-toggle-unknown'),
    blocked: $('dsp-toggle-blocked'),
    changed: $('dsp-toggle-changed'),
    paths: $('dsp-toggle-paths'),
    xray: $('dsp-toggle-xray'),
  };
  controls.risk.checked = !threeD && data.params.risk;
  controls.risk.disabled = !data.params.risk;
  controls.unknown.checked = !threeD;
  // The robot radius's blocked zone: on by default on 2D maps (in 3D its shell hides the walls).
  controls.blocked.checked = !threeD && data.params.blocked;
  controls.blocked.disabled = !data.params.blocked;
  let clipZ = threeD ? sz : 1;  // cubes whose bottom is at or above clipZ are not drawn

  function fillLayer(name) {
    const mesh = meshes[name];
    const info = data.layers[name];
    const b = info.block;
    const [nx, ny] = info.dims;
    const bz = threeD ? b : 1;
    let n = 0;
    if (controls[name].checked) {
      // Risk and unknown cells are drawn smaller in 3D so that the occupied cubes stay visible,
      // and as flat tiles on a 2D map.
      const shrink = name === 'occupied' || !threeD ? 1 : name === 'risk' ? 0.6 : name === 'blocked' ? 0.9 : 0.8;
      for (const [index, value] of state[name]) {
        const i = index % nx;
        const j = Math.floor(index / nx) % ny;
        const k = Math.floor(index / (nx * ny));
        const z0 = k * bz;
        if (z0 >= clipZ) continue;
        const ex = Math.min(b, sx - i * b);
        const ey = Math.min(b, sy - j * b);
        const flat = { occupied: 1, risk: 0.12, blocked: 0.09, unknown: 0.06 };
        const ez = threeD ? Math.min(b, sz - z0) : flat[name];
        let c;
        if (name === 'occupied') {
          c = threeD ? heightRgb((z0 + ez / 2 - heights.lo) / (heights.hi - heights.lo)) : C.occupied_2d;
        } else if (name === 'risk') {
          c = riskRgb(value / 255);
        } else if (name === 'blocked') {
          c = C.blocked;
        } else {
          c = C.unknown;
        }
        const m = (1 - shrink) / 2;
        setBox(mesh, n++, i * b + ex * m, j * b + ey * m, z0 + (threeD ? ez * m : 0),
               ex * shrink, ey * shrink, ez * (threeD ? shrink : 1), c);
      }
    }
    mesh.count = n;
    mesh.visible = n > 0;
    mesh.instanceMatrix.needsUpdate = true;
    if (mesh.instanceColor) mesh.instanceColor.needsUpdate = true;
  }

  function fillChanged() {
    const mesh = meshes.changed;
    let n = 0;
    if (controls.changed.checked && currentStage > 0) {
      const c = changedCells[currentStage];
      for (let i = 0; i < c.idx.length; ++i) {
        const index = c.idx[i];
        const x = index % sx;
        const y = Math.floor(index / sx) % sy;
        const z = Math.floor(index / (sx * sy));
        if (z >= clipZ) continue;
        const h = threeD ? 0.7 : 0.3;
        setBox(mesh, n++, x + 0.15, y + 0.15, z + (threeD ? 0.15 : 1.0), 0.7, 0.7, h,
               C.changed[c.val[i] - 1]);
      }
    }
    mesh.count = n;
    mesh.visible = n > 0;
    mesh.instanceMatrix.needsUpdate = true;
    if (mesh.instanceColor) mesh.instanceColor.needsUpdate = true;
  }

  // The map's extent: a floor for a 2D map, the box's edges for a 3D one.
  if (threeD) {
    const edges = new THREE.LineSegments(
      new THREE.EdgesGeometry(new THREE.BoxGeometry(sx, sy, sz)),
      new THREE.LineBasicMaterial({ color: 0x7a8594 }),
    );
    edges.position.copy(centre);
    scene.add(edges);
  } else {
    const floor = new THREE.Mesh(
      new THREE.PlaneGeometry(sx, sy),
      new THREE.MeshBasicMaterial({ color: 0xffffff }),
    );
    floor.position.set(sx / 2, sy / 2, -0.01);
    scene.add(floor);
  }

  // ---- paths -----------------------------------------------------------------------------------

  let radius = Math.max(0.15, diag / 300);  // of path tubes, cells; set by measureContent()
  const tube = new THREE.CylinderGeometry(1, 1, 1, 10, 1, true);
  const ball = new THREE.SphereGeometry(1, 14, 10);
  const cube = new THREE.BoxGeometry(1, 1, 1);
  const pathGroup = new THREE.Group();
  scene.add(pathGroup);
  const yAxis = new THREE.Vector3(0, 1, 0);

  function pointAt(xyz, i) {
    return new THREE.Vector3(xyz[3 * i], flipY(xyz[3 * i + 1]), xyz[3 * i + 2]);
  }

  function pointsShown(p) {
    const n = p.at_stage ? Math.min(p.n, p.at_stage[currentStage]) : p.n;
    return n;
  }

  function shownAtStage(p) {
    return p.stage < 0 || p.stage === currentStage;
  }

  // A plan that failed is drawn as its start and goal markers only.
  function drawsLine(p) {
    return p.kind !== 'plan' || p.status === '' || p.status === 'ok';
  }

  function addTube(p, n, r, material, order) {
    const segments = new THREE.InstancedMesh(tube, material, Math.max(1, n - 1));
    const joints = new THREE.InstancedMesh(ball, material, Math.max(1, n));
    const q = new THREE.Quaternion();
    const s = new THREE.Vector3();
    let count = 0;
    for (let i = 0; i + 1 < n; ++i) {
      const a = pointAt(p.xyz, i);
      const b = pointAt(p.xyz, i + 1);
      const d = b.clone().sub(a);
      const length = d.length();
      if (length === 0) continue;
      q.setFromUnitVectors(yAxis, d.divideScalar(length));
      s.set(r, length, r);
      matrix.compose(a.add(b).multiplyScalar(0.5), q, s);
      segments.setMatrixAt(count++, matrix);
    }
    segments.count = count;
    q.identity();
    for (let i = 0; i < n; ++i) {
      s.set(r, r, r);
      matrix.compose(pointAt(p.xyz, i), q, s);
      joints.setMatrixAt(i, matrix);
    }
    joints.count = n;
    for (const m of [segments, joints]) {
      m.frustumCulled = false;
      m.renderOrder = order;
      pathGroup.add(m);
    }
  }

  let pathsDrawn = 0;
  function fillPaths() {
    for (const child of pathGroup.children.slice()) {
      pathGroup.remove(child);
      if (child.isInstancedMesh) child.dispose();
    }
    pathsDrawn = 0;
    if (!controls.paths.checked) return;
    for (const p of paths) {
      if (!shownAtStage(p)) continue;
      const n = pointsShown(p);
      const colour = setColour(rgb(p.colour)).clone();
      // Two passes: the path lit and hidden where walls stand in front of it, then (unless
      // switched off) the same shapes flat and translucent, drawn last and over everything, so
      // that a path inside a tunnel still shows through the tunnel's walls.
      const passes = [{ material: new THREE.MeshLambertMaterial({ color: colour }), order: 0 }];
      if (controls.xray.checked) {
        passes.push({
          material: new THREE.MeshBasicMaterial({ color: colour, transparent: true, opacity: 0.6,
                                                  depthTest: false, depthWrite: false }),
          order: 10,
        });
      }
      const line = drawsLine(p) && n >= 2;
      if (line) ++pathsDrawn;
      for (const { material, order } of passes) {
        if (line) {
          const r = p.kind === 'smoothed' ? radius : p.kind === 'track' ? radius * 0.8 : radius * 0.55;
          addTube(p, n, r, material, order);
        }
        const marker = (geometry, scale, at) => {
          const m = new THREE.Mesh(geometry, material);
          m.scale.setScalar(scale);
          m.position.copy(pointAt(p.xyz, at));
          m.renderOrder = order;
          pathGroup.add(m);
        };
        if (p.kind === 'plan' && n >= 1) {
          // Start: a sphere; goal: a cube (as the PNG's disc and square).
          marker(ball, radius * 2.4, 0);
          marker(cube, radius * 4.2, n - 1);
        } else if (p.kind === 'track' && n >= 1) {
          marker(ball, radius * 2.6, n - 1);
        }
      }
    }
  }

  // ---- legend, notes, scale bar ----------------------------------------------------------------

  function el(tag, cls, text) {
    const e = document.createElement(tag);
    if (cls) e.className = cls;
    if (text !== undefined) e.textContent = text;
    return e;
  }
  function legendRow(parent, swatch, text, sub) {
    const row = el('div', 'dsp-legend-row');
    row.appendChild(swatch);
    const t = el('div');
    t.appendChild(el('div', '', text));
    if (sub) t.appendChild(el('div', 'dsp-legend-sub', sub));
    row.appendChild(t);
    parent.appendChild(row);
    return row;
  }
  function swatch(c, opacity) {
    const s = el('span', 'dsp-swatch');
    s.style.background = css(c);
    if (opacity !== undefined) s.style.opacity = opacity;
    return s;
  }
  function ramp(stops) {
    const s = el('span', 'dsp-ramp');
    s.style.background = `linear-gradient(to right, ${stops.map(css).join(', ')})`;
    return s;
  }
  const metres = (cells) => {
    const m = cells * res;
    return (Math.abs(m) >= 100 ? m.toFixed(0) : Math.abs(m) >= 1 ? m.toFixed(2) : m.toFixed(3)) + ' m';
  };
  const number = (v, digits) => (v === null || v === undefined ? '' : Number(v).toFixed(digits));

  $('dsp-title').textContent = data.title;
  const notes = $('dsp-notes');
  notes.appendChild(el('div', '', `${sx} x ${sy}${threeD ? ' x ' + sz : ''} cells of ${res} m`));
  for (const line of data.notes) notes.appendChild(el('div', '', line));
  const layerNotes = $('dsp-layer-notes');
  for (const name of layerNames) {
    if (name === 'risk' && !data.params.risk) continue;
    if (name === 'blocked' && !data.params.blocked) continue;
    layerNotes.appendChild(el('div', '', `${name}: ${data.layers[name].note}`));
  }
  if (stages.some((s) => s.changed.total > s.changed.n)) {
    layerNotes.appendChild(el('div', '', 'changed cells: at most ' +
      Math.max(...stages.map((s) => s.changed.n)) + ' drawn per stage (every k-th above that)'));
  }

  function fillLegend() {
    const legend = $('dsp-legend');
    legend.textContent = '';
    legend.appendChild(el('div', '', 'Legend')).style.fontWeight = '600';
    const oz = data.origin[2];
    if (threeD) {
      legendRow(legend, ramp([C.height_low, C.height_high]), 'occupied, by height',
                `z ${metres(heights.lo + oz / res)} (dark) to ${metres(heights.hi + oz / res)} (light)`);
    } else {
      legendRow(legend, swatch(C.occupied_2d), 'occupied');
    }
    if (data.params.risk) {
      const cu = data.params.unknown_cost;
      legendRow(legend, ramp([C.risk_low, C.risk_mid, C.risk_high]), 'risk cost C_r of free cells',
                `0 to ${cu / 2} (C_u / 2); r = ${data.params.risk_radius}, ${data.params.risk_formula}`);
    }
    if (data.params.blocked) {
      legendRow(legend, swatch(C.blocked, 0.85), 'blocked by the robot radius',
                `cells within ${data.params.robot_radius_m} m of an occupied cell`);
    }
    legendRow(legend, swatch(C.unknown, 0.6), threeD ? 'unknown next to free space' : 'unknown');
    if (stages.length > 1) {
      legendRow(legend, swatch(C.changed[2]), 'changed this stage: now occupied');
      legendRow(legend, swatch(C.changed[0]), '... now free');
      legendRow(legend, swatch(C.changed[1]), '... now unknown');
    }
    for (const p of paths) {
      if (!shownAtStage(p)) continue;
      const parts = [];
      if (p.status) parts.push(p.status);
      if (p.cost !== null) parts.push('cost ' + number(p.cost, 3));
      if (p.length_m !== null) parts.push('length ' + number(p.length_m, 3) + ' m');
      if (p.kind === 'track') parts.push(pointsShown(p) + ' cells');
      const row = legendRow(legend, swatch(rgb(p.colour)), p.label || p.kind, parts.join(', '));
      row.dataset.dspPath = p.kind;
    }
    if (paths.some((p) => p.kind === 'plan')) {
      legend.appendChild(el('div', 'dsp-legend-sub', 'sphere: start, cube: goal'));
    }
  }

  const niceSteps = [1, 2, 5];
  function updateScale() {
    const cellsPerPixel = (camera.right - camera.left) / camera.zoom / window.innerWidth;
    const targetM = 120 * cellsPerPixel * res;
    const p = Math.pow(10, Math.floor(Math.log10(targetM)));
    let nice = p;
    for (const s of niceSteps) if (s * p <= targetM) nice = s * p;
    const px = nice / res / cellsPerPixel;
    $('dsp-scale-bar').style.width = px.toFixed(0) + 'px';
    const text = nice >= 1 ? nice.toFixed(0) + ' m' : nice >= 0.01 ? (nice * 100).toFixed(0) + ' cm' : (nice * 1000).toFixed(0) + ' mm';
    $('dsp-scale-label').textContent = text + (view.elevation > 0 && view.elevation < 90 * DEG ? ' (in the view plane)' : '');
  }

  // ---- the test contract and drawing -----------------------------------------------------------

  function publish() {
    body.dataset.dspVoxels = String(meshes.occupied.count);
    body.dataset.dspRisk = String(meshes.risk.count);
    body.dataset.dspUnknown = String(meshes.unknown.count);
    body.dataset.dspBlocked = String(meshes.blocked.count);
    body.dataset.dspChanged = String(meshes.changed.count);
    body.dataset.dspPaths = String(pathsDrawn);
    body.dataset.dspStage = String(currentStage);
  }

  let pending = false;
  let frames = 0;
  function requestRender() {
    if (pending) return;
    pending = true;
    requestAnimationFrame(() => {
      pending = false;
      place();
      renderer.render(scene, camera);
      updateScale();
      publish();
      ++frames;
      body.dataset.dspFrames = String(frames);
      if (frames === 1) requestAnimationFrame(() => { body.dataset.dspReady = '1'; });
    });
  }

  function refresh(layers) {
    for (const name of layers) {
      if (name === 'changed') fillChanged();
      else if (name === 'paths' || name === 'xray') fillPaths();
      else fillLayer(name);
    }
    requestRender();
  }
  const everything = ['occupied', 'risk', 'unknown', 'blocked', 'changed', 'paths'];

  function setStage(k) {
    stateAt(k);
    const s = stages[k];
    $('dsp-stage-value').textContent = `${k} / ${stages.length - 1}`;
    $('dsp-stage-label').textContent = stages.length > 1
      ? `stage ${k}: ${s.label}${k > 0 ? ` (${s.changed.total} cells changed)` : ''}` : '';
    fillLegend();
    refresh(everything);
  }

  // ---- controls --------------------------------------------------------------------------------

  for (const name of Object.keys(controls)) {
    controls[name].addEventListener('change', () => refresh([name]));
  }
  $('dsp-toggle-panels').addEventListener('change', (e) => {
    for (const id of ['dsp-info', 'dsp-legend']) $(id).style.display = e.target.checked ? '' : 'none';
  });
  $('dsp-reset').addEventListener('click', () => setView('reset'));
  $('dsp-top').addEventListener('click', () => setView('top'));
  $('dsp-side').addEventListener('click', () => setView('side'));
  if (!threeD) $('dsp-side').style.display = 'none';

  const clip = $('dsp-clip');
  if (threeD) {
    clip.max = String(sz);
    clip.value = String(sz);
    const showClip = () => {
      $('dsp-clip-label').textContent = clipZ >= sz ? 'off' : 'z = ' + metres(clipZ + data.origin[2] / res);
    };
    showClip();
    clip.addEventListener('input', () => {
      clipZ = Number(clip.value);
      showClip();
      refresh(['occupied', 'risk', 'unknown', 'blocked', 'changed']);
    });
  } else {
    $('dsp-clip-row').style.display = 'none';
  }

  const stageSlider = $('dsp-stage');
  if (stages.length > 1) {
    stageSlider.max = String(stages.length - 1);
    stageSlider.value = String(data.initial_stage);
    stageSlider.addEventListener('input', () => setStage(Number(stageSlider.value)));
  } else {
    $('dsp-stage-row').style.display = 'none';
    $('dsp-changed-toggle').style.display = 'none';
  }

  // Orbit (left drag), pan (right or shift drag), zoom (wheel, about the pointer).
  const canvas = renderer.domElement;
  let drag = null;
  canvas.addEventListener('contextmenu', (e) => e.preventDefault());
  canvas.addEventListener('pointerdown', (e) => {
    drag = { x: e.clientX, y: e.clientY, pan: e.button === 2 || e.button === 1 || e.shiftKey };
    canvas.setPointerCapture(e.pointerId);
  });
  canvas.addEventListener('pointerup', (e) => {
    drag = null;
    canvas.releasePointerCapture(e.pointerId);
  });
  canvas.addEventListener('pointermove', (e) => {
    if (!drag) return;
    const dx = e.clientX - drag.x;
    const dy = e.clientY - drag.y;
    drag.x = e.clientX;
    drag.y = e.clientY;
    if (drag.pan || !threeD) {
      const perPixel = (camera.right - camera.left) / camera.zoom / window.innerWidth;
      const right = new THREE.Vector3().setFromMatrixColumn(camera.matrixWorld, 0);
      const up = new THREE.Vector3().setFromMatrixColumn(camera.matrixWorld, 1);
      view.target.addScaledVector(right, -dx * perPixel).addScaledVector(up, dy * perPixel);
    } else {
      view.azimuth -= dx * 0.008;
      view.elevation = Math.max(-89 * DEG, Math.min(90 * DEG, view.elevation + dy * 0.008));
    }
    requestRender();
  });
  canvas.addEventListener('wheel', (e) => {
    e.preventDefault();
    const rect = canvas.getBoundingClientRect();
    const nx = ((e.clientX - rect.left) / rect.width) * 2 - 1;
    const ny = 1 - ((e.clientY - rect.top) / rect.height) * 2;
    const right = new THREE.Vector3().setFromMatrixColumn(camera.matrixWorld, 0);
    const up = new THREE.Vector3().setFromMatrixColumn(camera.matrixWorld, 1);
    const before = view.zoom;
    view.zoom = Math.min(2000, Math.max(0.05, view.zoom * Math.exp(-e.deltaY * 0.0015)));
    // Keep the point under the pointer where it is.
    const shift = 1 / before - 1 / view.zoom;
    view.target.addScaledVector(right, nx * camera.right * shift).addScaledVector(up, ny * camera.top * shift);
    requestRender();
  }, { passive: false });
  window.addEventListener('resize', () => {
    renderer.setSize(window.innerWidth, window.innerHeight);
    requestRender();
  });

  stateAt(data.initial_stage);
  measureContent();
  setView('reset');
  setStage(data.initial_stage);
})();
