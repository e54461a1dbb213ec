// The pages of `dsp render --html` and `dsp simulate --html` in a real browser: Debian's chromium,
// headless, WebGL through SwiftShader, driven by playwright-core (node's test runner). For each
// shipped map type the page must become ready (data-dsp-ready="1" on <body>), draw the cube and
// path counts that the C++ side reports and that this file computes from the map files itself,
// show a picture that is not blank and that changes when paths or layers are toggled, and make
// no network request. Screenshots go to DSP_SCREENSHOT_DIR (default: a temporary folder).
//
// Environment: DSP_BINARY (the dsp program), DSP_TEST_DATA_DIR, DSP_EXAMPLES_DIR, DSP_CHROMIUM
// (default /usr/bin/chromium).
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { readFileSync } from 'node:fs';
import { join } from 'node:path';
import {
  afterFrame, assertNoNetwork, assertNotBlank, close, counts, difference, launch, open, page, pixels, shots,
  toggle,
} from './helpers.mjs';

const data = process.env.DSP_TEST_DATA_DIR;
const examples = process.env.DSP_EXAMPLES_DIR;
assert.ok(data && examples, 'DSP_TEST_DATA_DIR and DSP_EXAMPLES_DIR are needed');
before(launch);
after(close);

// ---- counts computed here from the map files, independently of dsp ------------------------------

// A Moving AI .map: occupied cells are '@', 'O', 'T' (dsp's reading, README "The cost model").
function movingAiOccupied(path) {
  const lines = readFileSync(path, 'utf8').split(/\r?\n/);
  const start = lines.indexOf('map') + 1;
  const height = Number(lines.find((l) => l.startsWith('height')).split(/\s+/)[1]);
  let n = 0;
  for (const row of lines.slice(start, start + height)) n += (row.match(/[@OT]/g) || []).length;
  return n;
}

// A Warframe .3dmap: the listed voxels are occupied; those with a face neighbour that is not
// listed (or outside the map) are on the surface.
function warframeSurface(path) {
  const lines = readFileSync(path, 'utf8').trim().split(/\r?\n/);
  const [, sx, sy, sz] = lines[0].split(/\s+/).map(Number);
  const key = (x, y, z) => x + sx * (y + sy * z);
  const occupied = new Set();
  const cells = [];
  for (const l of lines.slice(1)) {
    const [x, y, z] = l.trim().split(/\s+/).map(Number);
    if (!occupied.has(key(x, y, z))) cells.push([x, y, z]);
    occupied.add(key(x, y, z));
  }
  const inside = (x, y, z) => x >= 0 && y >= 0 && z >= 0 && x < sx && y < sy && z < sz;
  const faces = [[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]];
  let n = 0;
  for (const [x, y, z] of cells) {
    if (faces.some(([dx, dy, dz]) => !inside(x + dx, y + dy, z + dz) ||
                                     !occupied.has(key(x + dx, y + dy, z + dz)))) ++n;
  }
  return n;
}

// ---- the tests ----------------------------------------------------------------------------------

test('2D Moving AI map: counts, a path changes the picture, toggles, no network', async () => {
  const map = join(data, 'movingai/2d/den201d.map');
  const plain = page('den201d_map', ['render', '--map', map]);
  const withPath = page('den201d_path', ['render', '--map', map, '--start', '4,8', '--goal', '33,24',
                                         '--smooth', 'polyline']);
  const occupied = movingAiOccupied(map);
  assert.equal(plain.voxels, occupied);
  assert.equal(withPath.voxels, occupied);
  assert.equal(withPath.paths, 2);  // the grid path and its smoothed polyline

  const a = await open(plain.file);
  const b = await open(withPath.file);
  assert.deepEqual((await counts(a.page)).voxels, occupied);
  const cb = await counts(b.page);
  assert.equal(cb.voxels, occupied);
  assert.equal(cb.paths, 2);
  assert.equal(cb.risk, withPath.risk);
  assert.ok(cb.risk > 0, 'the risk layer is drawn on 2D maps');
  const pa = await pixels(a.page);
  const pb = await pixels(b.page);
  assertNotBlank(pa, 'den201d');
  const d = difference(pa, pb);
  assert.ok(d > 0.005, `drawing the path changed only ${(d * 100).toFixed(2)}% of the picture`);
  await b.page.screenshot({ path: join(shots, 'html_den201d.png') });

  // Toggles: paths off gives the picture without paths; risk off hides the risk cells.
  await toggle(b.page, 'dsp-toggle-paths');
  assert.equal((await counts(b.page)).paths, 0);
  assert.ok(difference(pb, await pixels(b.page)) > 0.005, 'hiding the paths changed nothing');
  const beforeRisk = await pixels(b.page);
  await toggle(b.page, 'dsp-toggle-risk');
  assert.equal((await counts(b.page)).risk, 0);
  assert.ok(difference(beforeRisk, await pixels(b.page)) > 0.002, 'hiding the risk layer changed nothing');
  await toggle(b.page, 'dsp-toggle-occupied');
  assert.equal((await counts(b.page)).voxels, 0);
  assertNoNetwork(a);
  assertNoNetwork(b);
  await a.context.close();
  await b.context.close();
});

test('3D Warframe map: surface cubes counted from the file, clipping, views, no network', async () => {
  const map = join(data, 'movingai/3d/Simple.3dmap');
  const p = page('simple', ['render', '--map', map, '--start', '56,76,52', '--goal', '48,85,45',
                            '--smooth', 'curve']);
  const surface = warframeSurface(map);
  assert.equal(p.voxels, surface);
  const o = await open(p.file);
  const c = await counts(o.page);
  assert.equal(c.voxels, surface);
  assert.equal(c.paths, 2);
  assert.equal(c.risk, 0, 'the risk layer is off at first on 3D maps');
  const first = await pixels(o.page);
  assertNotBlank(first, 'Simple');
  await o.page.screenshot({ path: join(shots, 'html_simple.png') });

  // Risk on: its cubes are drawn and the picture changes.
  await toggle(o.page, 'dsp-toggle-risk');
  assert.equal((await counts(o.page)).risk, p.risk);
  assert.ok(difference(first, await pixels(o.page)) > 0.002, 'showing the risk layer changed nothing');
  await toggle(o.page, 'dsp-toggle-risk');

  // Clipping at the median voxel height leaves some of the cubes, but not all.
  const heights = readFileSync(map, 'utf8').trim().split(/\r?\n/).slice(1)
    .map((l) => Number(l.trim().split(/\s+/)[2])).sort((a, b) => a - b);
  const middle = heights[Math.floor(heights.length / 2)];
  await afterFrame(o.page, () => o.page.$eval('#dsp-clip', (e, z) => {
    e.value = String(z);
    e.dispatchEvent(new Event('input'));
  }, middle));
  const clipped = (await counts(o.page)).voxels;
  assert.ok(clipped < surface && clipped > 0, `clipping at z = ${middle} left ${clipped} of ${surface} cubes`);

  // The views change the picture.
  const clippedPicture = await pixels(o.page);
  await afterFrame(o.page, () => o.page.click('#dsp-top'));
  const top = await pixels(o.page);
  assert.ok(difference(clippedPicture, top) > 0.005, 'the top-down view looks like the first');
  await afterFrame(o.page, () => o.page.click('#dsp-side'));
  assert.ok(difference(top, await pixels(o.page)) > 0.005, 'the side view looks like the top-down one');
  // Orbit with the mouse.
  const before = await pixels(o.page);
  await afterFrame(o.page, async () => {
    await o.page.mouse.move(600, 400);
    await o.page.mouse.down();
    await o.page.mouse.move(700, 450, { steps: 4 });
    await o.page.mouse.up();
  });
  assert.ok(difference(before, await pixels(o.page)) > 0.005, 'dragging did not orbit');
  assertNoNetwork(o);
  await o.context.close();
});

test('OctoMap with --updates: the stage slider shows each stage, its changes and its path', async () => {
  const map = join(data, 'octomap/geb079.bt');
  const p = page('geb079_updates', ['render', '--map', map, '--updates', join(data, 'octomap/geb079_replan.updates'),
                                    '--start', '355,34,11', '--goal', '60,100,8']);
  assert.ok(p.stages > 2);
  const o = await open(p.file);
  let c = await counts(o.page);
  assert.equal(c.stage, p.shown);
  assert.equal(c.voxels, p.voxels);
  assert.equal(c.paths, p.paths);
  assert.ok(c.changed > 0, 'the last stage shows its changed cells');
  const last = await pixels(o.page);
  assertNotBlank(last, 'geb079');
  await o.page.screenshot({ path: join(shots, 'html_geb079_updates.png') });
  await afterFrame(o.page, () => o.page.$eval('#dsp-stage', (e) => {
    e.value = '0';
    e.dispatchEvent(new Event('input'));
  }));
  c = await counts(o.page);
  assert.equal(c.stage, 0);
  assert.equal(c.changed, 0, 'stage 0 changes nothing');
  assert.equal(c.paths, 1);
  // Stage 0 is the map itself: the same cubes as the page of the map alone.
  const alone = page('geb079', ['render', '--map', map]);
  assert.equal(c.voxels, alone.voxels);
  assert.ok(difference(last, await pixels(o.page)) > 0.0005, 'stage 0 looks like the last stage');
  assertNoNetwork(o);
  await o.context.close();
});

test('a big OctoMap (freiburg1_360): merged under the cap, ready, not blank', async () => {
  const p = page('freiburg', ['render', '--map', join(data, 'octomap/freiburg1_360.bt')]);
  assert.ok(p.voxels <= 250_000, `${p.voxels} cubes`);
  assert.ok(p.block >= 2, 'freiburg1_360 has more surface voxels than the cap');
  assert.ok(p.bytes < 3_000_000, `${p.bytes} bytes`);
  const o = await open(p.file);
  assert.equal((await counts(o.page)).voxels, p.voxels);
  const text = await o.page.textContent('#dsp-layer-notes');
  assert.match(text, /merged into 2 x 2 x 2-cell blocks/);
  assertNotBlank(await pixels(o.page), 'freiburg1_360');
  await o.page.screenshot({ path: join(shots, 'html_freiburg.png') });
  assertNoNetwork(o);
  await o.context.close();
});

test('ROS map: 2D from a .yaml, unknown cells toggled', async () => {
  const p = page('turtlebot3', ['render', '--map', join(data, 'rosmap/turtlebot3_world.yaml'),
                                '--start-world', '-1.9,-0.5', '--goal-world', '1.9,0.5']);
  const o = await open(p.file);
  const c = await counts(o.page);
  assert.equal(c.voxels, p.voxels);
  assert.equal(c.unknown, p.unknown);
  assert.ok(c.unknown > 0);
  assert.equal(c.paths, 1);
  const first = await pixels(o.page);
  assertNotBlank(first, 'turtlebot3_world');
  await toggle(o.page, 'dsp-toggle-unknown');
  assert.equal((await counts(o.page)).unknown, 0);
  assert.ok(difference(first, await pixels(o.page)) > 0.01, 'hiding the unknown cells changed nothing');
  assertNoNetwork(o);
  await o.context.close();
});

test('ROS map with a robot radius: the blocked zone drawn, toggled, in the legend', async () => {
  const p = page('turtlebot3_radius', ['render', '--map', join(data, 'rosmap/turtlebot3_world.yaml'),
                                       '--robot-radius', '0.15', '--start-world', '-1.9,-0.5',
                                       '--goal-world', '1.9,0.5']);
  assert.ok(p.blocked > 0);
  const o = await open(p.file);
  const c = await counts(o.page);
  assert.equal(c.blocked, p.blocked);
  const legend = await o.page.evaluate(() => document.getElementById('dsp-legend').textContent);
  assert.ok(legend.includes('blocked by the robot radius'), legend);
  const first = await pixels(o.page);
  assertNotBlank(first, 'turtlebot3_world with a radius');
  await toggle(o.page, 'dsp-toggle-blocked');
  assert.equal((await counts(o.page)).blocked, 0);
  assert.ok(difference(first, await pixels(o.page)) > 0.002, 'hiding the blocked zone changed nothing');
  assertNoNetwork(o);
  await o.context.close();
});

test('dsp simulate --html: the mission stage by stage, the track growing', async () => {
  const tunnel = join(examples, 'tunnel');
  const p = page('tunnel', ['simulate', '--truth', join(tunnel, 'truth.map'), '--prior', join(tunnel, 'prior.map'),
                            '--start', '10,4', '--goal', '50,4']);
  assert.ok(p.stages > 10);
  const o = await open(p.file);
  let c = await counts(o.page);
  assert.equal(c.stage, p.stages - 1);
  assert.equal(c.paths, p.paths);
  const end = await pixels(o.page);
  assertNotBlank(end, 'tunnel');
  await o.page.screenshot({ path: join(shots, 'html_tunnel.png') });
  const track = async () => o.page.$$eval('[data-dsp-path="track"]', (rows) => rows.map((r) => r.textContent).join());
  const trackAtEnd = await track();
  assert.match(trackAtEnd, /reached/);
  // A stage whose replans saw changes (read from the page's data).
  const k = await o.page.evaluate(() =>
    JSON.parse(document.getElementById('dsp-data').textContent).stages.findIndex((s, i) => i > 0 && s.changed.n > 0));
  assert.ok(k > 0, 'no stage with changed cells');
  await afterFrame(o.page, () => o.page.$eval('#dsp-stage', (e, v) => {
    e.value = String(v);
    e.dispatchEvent(new Event('input'));
  }, k));
  c = await counts(o.page);
  assert.equal(c.stage, k);
  assert.ok(c.changed > 0, `the sensor changed cells at stage ${k}`);
  assert.equal(c.paths, 3, 'the first plan, the plan of the stage and the track');
  assert.notEqual(await track(), trackAtEnd, 'the track legend shows the cells travelled so far');
  assert.ok(difference(end, await pixels(o.page)) > 0.002, `stage ${k} looks like the end`);
  assertNoNetwork(o);
  await o.context.close();
});
