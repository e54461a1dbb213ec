// The page of a mine-scale map in a real browser: the synthetic mine of bench/mine_gen.cpp at
// 0.4 m (500 m x 500 m x 30 m, 117 M cells, 1.8% mapped) with the robot's plan along its drifts.
// The page must become ready with the counts dsp reports, merged under the caps, and the planned
// path, which runs inside tunnels whose walls stand between it and the default view, must still
// show: hiding the path must change about as much of the picture with the walls drawn as without
// them.
//
// Environment: DSP_BINARY, DSP_MINE_GEN (bench's dsp_mine_gen), DSP_CHROMIUM, DSP_SCREENSHOT_DIR.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import { readFileSync } from 'node:fs';
import { join } from 'node:path';
import {
  afterFrame, assertNoNetwork, assertNotBlank, close, counts, difference, launch, open, page, pixels, shots,
  toggle, work,
} from './helpers.mjs';

const mineGen = process.env.DSP_MINE_GEN;
assert.ok(mineGen, 'DSP_MINE_GEN is needed');
before(launch);
after(close);

// The first query of the generator's PREFIX.queries: the robot (lower level, west drift) to the
// lower level's far corner, a path through several drifts.
function robotQuery(prefix) {
  const line = readFileSync(prefix + '.queries', 'utf8').split(/\r?\n/)
    .find((l) => l.trim() && !l.startsWith('#'));
  const v = line.trim().split(/\s+/);
  return { start: v.slice(0, 3).join(','), goal: v.slice(3, 6).join(',') };
}

test('a 500 m mine at 0.4 m: merged under the caps, and the path in its tunnels visible', async () => {
  const prefix = join(work, 'mine_0.4');
  execFileSync(mineGen, ['--resolution', '0.4', '--out', prefix], { encoding: 'utf8' });
  const q = robotQuery(prefix);
  const p = page('mine', ['render', '--map', prefix + '.bt', '--start', q.start, '--goal', q.goal]);
  assert.equal(p.paths, 1);
  assert.ok(p.voxels <= 250_000 && p.risk <= 200_000 && p.unknown <= 150_000, 'over a cap');
  assert.ok(p.block >= 2, 'the mine has more surface voxels than the cap');
  const o = await open(p.file);
  let c = await counts(o.page);
  assert.equal(c.voxels, p.voxels);
  assert.equal(c.paths, 1);
  const withPath = await pixels(o.page);
  assertNotBlank(withPath, 'mine');
  await o.page.screenshot({ path: join(shots, 'html_mine.png') });

  // How much of the picture the path is, with the walls drawn and without them.
  await toggle(o.page, 'dsp-toggle-paths');
  assert.equal((await counts(o.page)).paths, 0);
  const walls = difference(withPath, await pixels(o.page));
  await toggle(o.page, 'dsp-toggle-occupied');
  assert.equal((await counts(o.page)).voxels, 0);
  const noWallsNoPath = await pixels(o.page);
  await toggle(o.page, 'dsp-toggle-paths');
  const open_ = difference(await pixels(o.page), noWallsNoPath);
  assert.ok(open_ > 0.002, `the path is ${(open_ * 100).toFixed(2)}% of the picture without walls`);
  assert.ok(walls >= 0.6 * open_,
            `with the walls drawn the path shows in ${(walls * 100).toFixed(2)}% of the picture, ` +
            `without them in ${(open_ * 100).toFixed(2)}%: the walls hide it`);

  // The map is a real test of it: drawn only where the walls do not stand in front of it (the
  // "through walls" pass off), the path shows far less.
  await toggle(o.page, 'dsp-toggle-occupied');
  const hiddenPass = await pixels(o.page);
  await toggle(o.page, 'dsp-toggle-xray');
  const litOnly = await pixels(o.page);
  await toggle(o.page, 'dsp-toggle-paths');
  const litOnlyShows = difference(litOnly, await pixels(o.page));
  assert.ok(litOnlyShows < 0.6 * open_,
            `without the pass over the walls the path still shows in ${(litOnlyShows * 100).toFixed(2)}% ` +
            'of the picture: the walls hide too little of it for this test to mean anything');
  assert.ok(difference(hiddenPass, litOnly) > 0.0005, 'switching "through walls" off changed nothing');
  c = await counts(o.page);
  assert.equal(c.voxels, p.voxels);
  assertNoNetwork(o);
  await o.context.close();
});
