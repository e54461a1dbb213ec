// What the browser tests share: running dsp for a page, opening it in headless chromium, and
// comparing what the canvas shows. Environment: DSP_BINARY (the dsp program), DSP_CHROMIUM
// (default /usr/bin/chromium), DSP_SCREENSHOT_DIR (default: a temporary folder).
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import { mkdtempSync, mkdirSync, statSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { pathToFileURL } from 'node:url';
import { chromium } from 'playwright-core';

export const dsp = process.env.DSP_BINARY;
assert.ok(dsp, 'DSP_BINARY is needed');
export const work = mkdtempSync(join(tmpdir(), 'dsp-browser-'));
export const shots = process.env.DSP_SCREENSHOT_DIR || work;
mkdirSync(shots, { recursive: true });

// ---- dsp ------------------------------------------------------------------------------------------

// Runs dsp; returns the counts of its "wrote X.html (N bytes: C occupied cubes, R risk, U unknown,
// P paths[, S stages, showing stage K][, B blocked by the robot radius])" line.
export function page(name, args) {
  const file = join(work, name + '.html');
  const out = execFileSync(dsp, [...args, '--html', file], { encoding: 'utf8' });
  const m = out.match(/wrote \S+\.html \((\d+) bytes: (\d+) occupied cubes(?: of (\d+) cells a side)?, (\d+) risk, (\d+) unknown, (\d+) paths(?:, (\d+) stages, showing stage (\d+))?(?:, (\d+) blocked by the robot radius)?\)/);
  assert.ok(m, 'dsp did not say what it wrote: ' + out);
  const [, bytes, voxels, block, risk, unknown, paths, stages, shown, blocked] = m;
  assert.equal(Number(bytes), statSync(file).size);
  return {
    file, bytes: Number(bytes), voxels: Number(voxels), block: Number(block || 1), risk: Number(risk),
    unknown: Number(unknown), paths: Number(paths), stages: Number(stages || 1), shown: Number(shown || 0),
    blocked: Number(blocked || 0),
  };
}

// ---- the browser ------------------------------------------------------------------------------

let browser;
export async function launch() {
  browser = await chromium.launch({
    executablePath: process.env.DSP_CHROMIUM || '/usr/bin/chromium',
    headless: true,
    // WebGL in software (SwiftShader); no background connections of the browser's own.
    args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader',
           '--disable-background-networking', '--disable-component-update', '--disable-sync',
           '--disable-quic', '--no-first-run', '--disable-default-apps'],
  });
}
export async function close() {
  await browser?.close();
}

// Opens a page file and waits for it to be ready; returns the page and every request it made.
export async function open(file, size = { width: 1200, height: 800 }) {
  const context = await browser.newContext({ viewport: size });
  const page = await context.newPage();
  const requests = [];
  page.on('request', (r) => requests.push(r.url()));
  const errors = [];
  page.on('pageerror', (e) => errors.push(e.message));
  await page.goto(pathToFileURL(file).href);
  try {
    await page.waitForFunction(() => document.body.dataset.dspReady === '1' || document.body.dataset.dspError,
                               null, { timeout: 240_000 });
  } catch (e) {
    throw new Error(`${file} did not become ready: ${errors.join('; ')}`);
  }
  const error = await page.evaluate(() => document.body.dataset.dspError);
  assert.equal(error, undefined, `the page reported: ${error}; ${errors.join('; ')}`);
  assert.deepEqual(errors, [], 'script errors');
  return { page, context, requests, url: pathToFileURL(file).href };
}

export async function counts(page) {
  return page.evaluate(() => {
    const d = document.body.dataset;
    return {
      voxels: Number(d.dspVoxels), risk: Number(d.dspRisk), unknown: Number(d.dspUnknown),
      changed: Number(d.dspChanged), paths: Number(d.dspPaths), stage: Number(d.dspStage),
      blocked: Number(d.dspBlocked), frames: Number(d.dspFrames),
    };
  });
}

// Waits until the page has drawn a frame after `action`.
export async function afterFrame(page, action) {
  const frames = (await counts(page)).frames;
  await action();
  await page.waitForFunction((f) => Number(document.body.dataset.dspFrames) > f, frames);
}

// The WebGL canvas, 4 x 4 pixel blocks averaged: a small grey-level picture to compare.
export async function pixels(page) {
  return page.evaluate(() => {
    const src = document.querySelector('#dsp-view canvas');
    const w = Math.floor(src.width / 4);
    const h = Math.floor(src.height / 4);
    const c = document.createElement('canvas');
    c.width = w;
    c.height = h;
    const g = c.getContext('2d');
    g.drawImage(src, 0, 0, w, h);
    const rgba = g.getImageData(0, 0, w, h).data;
    const out = [];
    for (let i = 0; i < rgba.length; i += 4) out.push(rgba[i] * 0.3 + rgba[i + 1] * 0.59 + rgba[i + 2] * 0.11);
    return out;
  });
}

// The fraction of blocks that differ by more than 8 grey levels.
export function difference(a, b) {
  assert.equal(a.length, b.length);
  let n = 0;
  for (let i = 0; i < a.length; ++i) if (Math.abs(a[i] - b[i]) > 8) ++n;
  return n / a.length;
}

// Not blank: the picture is not one colour, and a fair share of it is not the background.
export function assertNotBlank(p, what) {
  const background = p[0];
  const other = p.filter((v) => Math.abs(v - background) > 8).length / p.length;
  assert.ok(other > 0.01, `${what}: only ${(other * 100).toFixed(2)}% of the picture is not background`);
}

export function assertNoNetwork(opened) {
  // The page itself is the only thing loaded; nothing else, from anywhere.
  assert.deepEqual(opened.requests, [opened.url], 'requests besides the page itself');
}

export async function toggle(page, id) {
  await afterFrame(page, () => page.click('#' + id));
}

