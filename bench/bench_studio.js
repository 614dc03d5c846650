// bench_studio.js - figures for the browser studio (never a test; nothing here asserts a timing): the
// bundle's size, the time to the first frame and to "ready", frame times while scrolling the sample list
// and typing a filter, the filter's latency, and memory (JS heap, wasm memory) around opening a
// 6000 x 4000 image, on a generated 10,000-sample dataset served by a real `affordance review`.
//
// usage: node bench/bench_studio.js --affordance build/bin/affordance --bundle build/wasm/studio
//          [--node-modules build/third_party/node/node_modules] [--chromium /usr/lib/chromium/chromium]
//          [--samples 10000] [--keep]
'use strict';
const fs = require('fs');
const path = require('path');
const zlib = require('zlib');
const H = require('../tests/web/studio_harness.js');

const root = path.resolve(__dirname, '..');
const args = H.parseArgs(process.argv.slice(2), {
  node_modules: path.join(root, 'build', 'third_party', 'node', 'node_modules'),
  chromium: '/usr/lib/chromium/chromium',
  samples: '10000',
});
for (const k of ['affordance', 'bundle']) {
  if (!args[k]) { console.error('bench_studio.js: --' + k + ' is required (see the usage at the top)'); process.exit(2); }
}
const N = parseInt(args.samples, 10);

// ---- a generated dataset ------------------------------------------------------------------------------
const crcTable = (() => {
  const t = new Uint32Array(256);
  for (let n = 0; n < 256; n++) { let c = n; for (let k = 0; k < 8; k++) c = c & 1 ? 0xedb88320 ^ (c >>> 1) : c >>> 1; t[n] = c >>> 0; }
  return t;
})();
function crc32(buf) { let c = 0xffffffff; for (let i = 0; i < buf.length; i++) c = crcTable[(c ^ buf[i]) & 0xff] ^ (c >>> 8); return (c ^ 0xffffffff) >>> 0; }
function chunk(type, body) {
  const len = Buffer.alloc(4); len.writeUInt32BE(body.length);
  const tb = Buffer.concat([Buffer.from(type, 'ascii'), body]);
  const crc = Buffer.alloc(4); crc.writeUInt32BE(crc32(tb));
  return Buffer.concat([len, tb, crc]);
}
// An RGB PNG: a smooth gradient, a tinted rectangle (the "object") and a grid.
function png(w, h, seed, rect) {
  const row = w * 3 + 1, raw = Buffer.alloc(row * h);
  for (let y = 0; y < h; y++) {
    raw[y * row] = 0;
    for (let x = 0; x < w; x++) {
      const i = y * row + 1 + x * 3;
      const inside = x >= rect[0] && x <= rect[2] && y >= rect[1] && y <= rect[3];
      const grid = (x % 64 === 0 || y % 64 === 0) ? 40 : 0;
      raw[i] = (inside ? 200 : 60 + (x * 120 / w)) - grid;
      raw[i + 1] = (inside ? 80 + (seed * 37) % 150 : 70 + (y * 100 / h)) - grid;
      raw[i + 2] = (inside ? 60 : 110 + (seed * 53) % 100) - grid;
    }
  }
  const ihdr = Buffer.alloc(13);
  ihdr.writeUInt32BE(w, 0); ihdr.writeUInt32BE(h, 4); ihdr[8] = 8; ihdr[9] = 2;
  return Buffer.concat([Buffer.from([0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a]), chunk('IHDR', ihdr),
                        chunk('IDAT', zlib.deflateSync(raw, { level: 3 })), chunk('IEND', Buffer.alloc(0))]);
}
// COCO compressed RLE of a filled rectangle [x0, y0, x1, y1] (inclusive) in an H x W mask: column-major
// runs starting with background, counts in pycocotools' 6-bit text form (ref: docs/reference/coco-rle.md).
function rectRle(w, h, r) {
  const runs = [r[0] * h + r[1]];
  const on = r[3] - r[1] + 1, gap = (h - 1 - r[3]) + r[1];
  for (let x = r[0]; x <= r[2]; x++) { runs.push(on); if (x < r[2]) runs.push(gap); }
  runs.push((h - 1 - r[3]) + (w - 1 - r[2]) * h);
  let s = '';
  for (let i = 0; i < runs.length; i++) {
    let x = runs[i];
    if (i > 2) x -= runs[i - 2];
    for (let more = true; more;) {
      let c = x & 0x1f;
      x >>= 5;
      more = (c & 0x10) ? x !== -1 : x !== 0;
      if (more) c |= 0x20;
      s += String.fromCharCode(c + 48);
    }
  }
  return { size: [h, w], counts: s };
}

const OBJECTS = [['mug', 'handle', 'grasp'], ['knife', 'handle', 'cut'], ['chair', 'seat', 'sit'],
  ['bottle', 'cap', 'open'], ['scissors', 'handles', 'hold'], ['cup', 'rim', 'drink'], ['spoon', 'bowl', 'scoop'],
  ['bicycle', 'saddle', 'ride'], ['door', 'knob', 'push'], ['kettle', 'spout', 'pour'], ['hammer', 'grip', 'hit'],
  ['bed', 'mattress', 'lie']];
const JUDGE = ['correct', 'wrong_part', 'partially_correct', 'incorrect'];

function makeDataset(dir) {
  fs.mkdirSync(path.join(dir, 'images'), { recursive: true });
  const W = 96, Hh = 72, distinct = 24;
  for (let k = 0; k < distinct; k++) fs.writeFileSync(path.join(dir, 'images', 'img' + k + '.png'),
                                                      png(W, Hh, k, [20 + k % 10, 14, 60 + k % 20, 50]));
  const BW = 6000, BH = 4000, bigRect = [2200, 1300, 3900, 2900];
  fs.writeFileSync(path.join(dir, 'images', 'big.png'), png(BW, BH, 7, bigRect));
  const samples = [], preds = [];
  for (let i = 0; i < N; i++) {
    const big = i === 1;   // the second sample: D from the first opens it
    const [obj, part, aff] = OBJECTS[i % OBJECTS.length];
    const w = big ? BW : W, h = big ? BH : Hh, k = i % distinct;
    const gt = big ? bigRect : [20 + k % 10, 14, 60 + k % 20, 50];
    const pr = big ? [2300, 1250, 4000, 2800] : [gt[0] + (i % 7) - 3, gt[1] + (i % 5) - 2, gt[2] + (i % 3), gt[3] - (i % 4)];
    const id = big ? 'big_6000x4000' : 's' + String(i).padStart(5, '0') + '_' + obj;
    samples.push({ id: id, image: big ? 'images/big.png' : 'images/img' + k + '.png', width: w, height: h,
                   instruction: 'Where would you ' + aff + ' this ' + obj + '? (sample ' + i + ')', object: obj,
                   part: part, affordance: aff, split: 'test', gt: { masks: [rectRle(w, h, gt)], boxes: [gt] } });
    const mask = rectRle(w, h, pr);
    const p = { id: id,
      response: '<think>The ' + part + ' of the ' + obj + ' is where one would ' + aff + ' it.</think>\n<rethink>' +
                'Checking the ' + part + ' again: it is.</rethink>\n<answer>[{"bbox_2d": [' + pr.join(',') +
                '], "point_2d": [' + ((pr[0] + pr[2]) >> 1) + ',' + ((pr[1] + pr[3]) >> 1) + '], "affordance": "' + aff + '"}]</answer>',
      coords: 'original', masks: [mask],
      items: [{ bbox_2d: pr, point_2d: [(pr[0] + pr[2]) >> 1, (pr[1] + pr[3]) >> 1], affordance: aff }],
      items_coords: 'original', item_masks: [mask] };
    if (i % 3 === 0) p.judge = { verdict: JUDGE[i % JUDGE.length], reason: 'generated' };
    preds.push(p);
  }
  fs.writeFileSync(path.join(dir, 'dataset.json'), JSON.stringify({ format: 'affordance-studio/dataset', version: 1, name: 'bench_studio' }) + '\n');
  fs.writeFileSync(path.join(dir, 'samples.jsonl'), samples.map((s) => JSON.stringify(s)).join('\n') + '\n');
  fs.writeFileSync(path.join(dir, 'predictions.jsonl'), preds.map((s) => JSON.stringify(s)).join('\n') + '\n');
  return samples;
}

// ---- measuring ----------------------------------------------------------------------------------------
function stats(xs) {
  if (!xs.length) return { n: 0 };
  const s = xs.slice().sort((a, b) => a - b);
  const q = (p) => s[Math.min(s.length - 1, Math.floor(p * s.length))];
  return { n: s.length, mean: s.reduce((a, b) => a + b, 0) / s.length, p50: q(0.5), p95: q(0.95), max: s[s.length - 1] };
}
function fmt(st) {
  return st.n ? 'mean ' + st.mean.toFixed(1) + ' ms, p50 ' + st.p50.toFixed(1) + ', p95 ' + st.p95.toFixed(1) +
                ', max ' + st.max.toFixed(1) + ' (' + st.n + ' frames)' : 'no frames';
}
const MiB = (b) => (b / 1048576).toFixed(1) + ' MiB';

// Frame intervals seen by requestAnimationFrame in the page and the studio's own frame_ms.last, while fn runs.
async function sampleFrames(page, fn) {
  await page.evaluate(() => {
    window.__benchFrames = { raf: [], app: [], work: [], on: true };
    let last = performance.now();
    const tick = (t) => {
      const f = window.__benchFrames;
      if (!f.on) return;
      f.raf.push(t - last); last = t;
      const s = window.__studio && window.__studio.state;
      if (s && s.frame_ms) f.app.push(s.frame_ms.last);
      if (window.__studioFrameWork !== undefined) f.work.push(window.__studioFrameWork);
      requestAnimationFrame(tick);
    };
    requestAnimationFrame(tick);
  });
  await fn();
  const f = await page.evaluate(() => { window.__benchFrames.on = false; return window.__benchFrames; });
  return { raf: stats(f.raf.slice(1)), app: stats(f.app), work: stats(f.work) };
}

async function memory(page) {
  return page.evaluate(() => ({
    jsUsed: performance.memory ? performance.memory.usedJSHeapSize : -1,
    jsTotal: performance.memory ? performance.memory.totalJSHeapSize : -1,
    wasm: window.__studioWasmBytes || -1,
  }));
}

async function main() {
  const tmp = H.mkTemp('aff-bench-studio-');
  const data = path.join(tmp, 'data');
  let server = null, browser = null;
  try {
    // bundle
    let raw = 0, gz = 0;
    const parts = [];
    for (const f of ['studio.wasm', 'studio.js', 'bridge.js', 'index.html']) {
      const b = fs.readFileSync(path.join(args.bundle, f));
      const g = zlib.gzipSync(b, { level: 9 }).length;
      raw += b.length; gz += g;
      parts.push(f + ' ' + (b.length / 1024).toFixed(0) + ' KiB (gzip -9 ' + (g / 1024).toFixed(0) + ')');
    }
    let ort = 0, ortGz = 0;
    for (const f of fs.readdirSync(path.join(args.bundle, 'ort'))) {
      const b = fs.readFileSync(path.join(args.bundle, 'ort', f));
      ort += b.length; ortGz += zlib.gzipSync(b, { level: 9 }).length;
    }
    console.log('bundle: ' + parts.join(', '));
    console.log('bundle: studio ' + (raw / 1024).toFixed(0) + ' KiB, gzip -9 ' + (gz / 1024).toFixed(0) +
                ' KiB; ONNX Runtime Web (ort/, loaded only for SAM) ' + MiB(ort) + ', gzip -9 ' + MiB(ortGz));

    let t = Date.now();
    const samples = makeDataset(data);
    console.log('dataset: ' + N + ' samples (one 6000x4000) written in ' + ((Date.now() - t) / 1000).toFixed(1) + ' s');
    t = Date.now();
    server = await H.startServer(args.affordance, ['--data', data, '--pred', path.join(data, 'predictions.jsonl'),
                                                   '--port', '0', '--web', args.bundle, '--quiet'], 120000);
    console.log('server: up in ' + ((Date.now() - t) / 1000).toFixed(1) + ' s at ' + server.url);

    const pw = H.requirePlaywright(args.node_modules);
    browser = await H.launchBrowser(pw, args.chromium, { width: 1400, height: 860 });
    const page = browser.page;
    t = Date.now();
    await page.goto(server.url);
    const ready = await H.waitState(page, 'ready', (s) => s.ready === true, 120000);
    const readyWall = Date.now() - t;
    const timing = await page.evaluate(() => window.__studioTiming);
    const nav = await page.evaluate(() => performance.getEntriesByType('navigation')[0].toJSON());
    console.log('load: first frame ' + Math.round(timing.firstFrame) + ' ms after navigation start; ready (' +
                ready.samples + ' samples listed) ' + readyWall + ' ms after goto; page DOMContentLoaded ' +
                Math.round(nav.domContentLoadedEventEnd) + ' ms');
    const mem0 = await memory(page);

    // Scrolling the list: wheel events over the left part of the window (where the list is).
    const scroll = await sampleFrames(page, async () => {
      await page.mouse.move(120, 430);
      for (let i = 0; i < 120; i++) { await page.mouse.wheel(0, 240); await page.waitForTimeout(16); }
      for (let i = 0; i < 60; i++) { await page.mouse.wheel(0, -480); await page.waitForTimeout(16); }
    });
    console.log('scroll the list: rAF intervals ' + fmt(scroll.raf) + '; studio frame_ms ' + fmt(scroll.app) +
                '; work in the frame callback (wasm + GL calls) ' + fmt(scroll.work));

    // Typing a filter: '/' focuses the search box; then latency from the last key to the new count.
    const text = 'kettle';
    const expected = samples.filter((s) => [s.id, s.instruction, s.object, s.part, s.affordance]
      .some((v) => String(v).toLowerCase().includes(text))).length;
    let latency = -1;
    const typing = await sampleFrames(page, async () => {
      await H.press(page, '/');
      await page.waitForTimeout(100);
      for (const ch of text) { await page.keyboard.type(ch); await page.waitForTimeout(60); }
      const t0 = Date.now();
      await H.waitState(page, 'filtered = ' + expected, (s) => s.filtered === expected, 10000);
      latency = Date.now() - t0;
      for (let i = 0; i < text.length; i++) { await H.press(page, 'Backspace'); await page.waitForTimeout(60); }
      await H.waitState(page, 'filtered = ' + N, (s) => s.filtered === N, 10000);
    }).catch((e) => { console.log('filter: ' + e.message.slice(0, 300)); return null; });
    if (typing) {
      console.log('type a filter ("' + text + '" -> ' + expected + ' of ' + N + '): rAF intervals ' + fmt(typing.raf) +
                  '; studio frame_ms ' + fmt(typing.app) +
                  '; work in the frame callback ' + fmt(typing.work));
      console.log('filter latency (last key -> state.filtered updated): ' + latency + ' ms (includes the 25 ms poll)');
    }
    await H.press(page, 'Escape');
    await page.mouse.click(700, 10);   // leave the search box

    // The 6000 x 4000 sample (index 1).
    const memBefore = await memory(page);
    const st0 = await H.state(page);
    if (st0.current.index !== 0) {
      for (let i = 0; i < 40 && (await H.state(page)).current.index > 0; i++) {
        await H.press(page, 'a'); await H.frames(page, 1);
      }
    }
    t = Date.now();
    await H.press(page, 'd');
    const big = await H.waitState(page, 'the 6000x4000 image shown',
                                  (s) => s.current.id === 'big_6000x4000' && s.view.image_size[0] === 6000, 60000)
      .catch((e) => { console.log('big image: ' + e.message.slice(0, 400)); return null; });
    const openMs = Date.now() - t;
    const memBig = await memory(page);
    const bigFrames = await sampleFrames(page, async () => { await page.waitForTimeout(1500); });
    // Back and forth across 40 samples (the big one twice) to see that memory stays bounded.
    for (let i = 0; i < 20; i++) { await H.press(page, 'd'); await H.frames(page, 1); }
    for (let i = 0; i < 20; i++) { await H.press(page, 'a'); await H.frames(page, 1); }
    await page.waitForTimeout(500);
    const memAfter = await memory(page);
    if (big) console.log('6000x4000: shown ' + openMs + ' ms after D (fetch + decode + downscale + upload); frames on it: ' + fmt(bigFrames.raf) +
                         '; work ' + fmt(bigFrames.work));
    const m = (x) => 'JS heap ' + MiB(x.jsUsed) + ' used / ' + MiB(x.jsTotal) + ', wasm memory ' + MiB(x.wasm);
    console.log('memory: after ready ' + m(mem0));
    console.log('memory: before the big image ' + m(memBefore));
    console.log('memory: on the big image ' + m(memBig));
    console.log('memory: after 40 more samples ' + m(memAfter));
    const errs = browser.logs.filter((l) => /^(error|pageerror)/.test(l) && !/favicon/.test(l));
    if (errs.length) console.log('browser console errors:\n  ' + errs.slice(0, 10).join('\n  '));
  } finally {
    if (browser) await browser.close().catch(() => {});
    if (server) await H.stopServer(server);
    if (!args.keep) fs.rmSync(tmp, { recursive: true, force: true });
    else console.log('kept ' + tmp);
  }
}

main().catch((e) => { console.error('bench_studio: ' + (e && e.stack ? e.stack : e)); process.exit(1); });
