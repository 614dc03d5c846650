// Native vs wasm: the same engine code must give bit-identical numbers in both builds.
// usage: node compare_native_wasm.js AFFORDANCE_BIN ENGINE_JS SAMPLE_DIR
// 1) a random dataset whose masks are encoded by the WASM build, scored by the NATIVE CLI and by
//    the wasm evalJsonl; 2) the bundled sample (its inline-RLE samples), the same way.
'use strict';
const fs = require('fs');
const os = require('os');
const path = require('path');
const { execFileSync } = require('child_process');

const [affBin, engineJs, sampleDir] = process.argv.slice(2);
let passed = 0, failed = 0;
function check(cond, what) {
  if (cond) { passed++; } else { failed++; console.log('FAIL ' + what); }
}

// A small deterministic PRNG (xorshift32) so the data never depends on the JS engine.
function rng(seed) {
  let s = seed >>> 0;
  return () => { s ^= s << 13; s >>>= 0; s ^= s >>> 17; s ^= s << 5; s >>>= 0; return s / 4294967296; };
}

function randomMask(r, h, w) {
  const m = new Uint8Array(h * w);
  const k = 1 + Math.floor(r() * 3);
  for (let e = 0; e < k; e++) {
    const cy = r() * h, cx = r() * w, ry = 2 + r() * h / 2.5, rx = 2 + r() * w / 2.5;
    for (let y = 0; y < h; y++) for (let x = 0; x < w; x++) {
      const dy = (y - cy) / ry, dx = (x - cx) / rx;
      if (dy * dy + dx * dx <= 1) m[y * w + x] = 1;
    }
  }
  return m;
}

function bytesToString(a) { let s = ''; for (let i = 0; i < a.length; i++) s += String.fromCharCode(a[i]); return s; }

function nativeEval(dir, pred) {
  const out = path.join(dir, 'per.jsonl');
  const json = JSON.parse(execFileSync(affBin, ['eval', '--data', dir, '--pred', pred, '--json', '-', '--per-sample', out],
    { stdio: ['ignore', 'pipe', 'ignore'] }).toString());
  const per = fs.readFileSync(out, 'utf8').trim().split('\n').map(l => JSON.parse(l));
  return { json, per };
}

function compare(E, dir, samplesText, predText, label) {
  fs.writeFileSync(path.join(dir, 'samples.jsonl'), samplesText);
  fs.writeFileSync(path.join(dir, 'pred.jsonl'), predText);
  const nat = nativeEval(dir, path.join(dir, 'pred.jsonl'));
  for (const rule of ['zero', 'drop', 'one']) {
    const w = JSON.parse(E.evalJsonl(samplesText, predText, rule));
    check(!w.error, `${label}: wasm error ${w.error}`);
    if (w.error) return;
    const n = rule === 'zero' ? nat.json : JSON.parse(execFileSync(affBin,
      ['eval', '--data', dir, '--pred', path.join(dir, 'pred.jsonl'), '--json', '-', '--empty-both', rule],
      { stdio: ['ignore', 'pipe', 'ignore'] }).toString());
    for (const k of ['count', 'missing', 'empty_both', 'gIoU', 'cIoU', 'P50', 'P50_95'])
      check(w.metrics[k] === n[k], `${label} ${rule} ${k}: wasm ${w.metrics[k]} native ${n[k]}`);
    if (rule === 'zero') {
      check(w.per_sample.length === nat.per.length, `${label}: per-sample count`);
      w.per_sample.forEach(([id, I, U, missing], i) => {
        const p = nat.per[i];
        check(p.id === id && p.intersection === I && p.union === U && p.missing === missing,
          `${label} sample ${id}: wasm ${I}/${U} native ${p.intersection}/${p.union}`);
      });
    }
  }
}

process.on('uncaughtException', e => { console.log('FAIL uncaught: ' + String(e.message).slice(0, 500)); process.exit(1); });
if (!fs.existsSync(engineJs)) {
  console.log(`FAIL the wasm engine ${engineJs} is missing: build it first (tools/build.sh wasm)`);
  process.exit(1);
}
require(path.resolve(engineJs))().then(E => {
  const tmp = fs.mkdtempSync(path.join(os.tmpdir(), 'aff-wasm-'));
  // 1) random data encoded by wasm
  const r = rng(20261212);
  const samples = [], preds = [];
  for (let i = 0; i < 60; i++) {
    const h = 10 + Math.floor(r() * 90), w = 10 + Math.floor(r() * 120);
    const gt = randomMask(r, h, w), pr = randomMask(r, h, w);
    if (i === 4) pr.fill(0), gt.fill(0);
    const enc = m => ({ size: [h, w], counts: E.rleEncodeRowMajor(bytesToString(m), h, w) });
    samples.push(JSON.stringify({ id: `r${i}`, image: `x${i}.png`, width: w, height: h, instruction: 'hold it',
      gt: { masks: [enc(gt)] } }));
    if (i !== 7) preds.push(JSON.stringify({ id: `r${i}`, coords: 'original', masks: i % 3 ? [enc(pr)] : [enc(pr), enc(gt)] }));
  }
  const d1 = path.join(tmp, 'random'); fs.mkdirSync(d1);
  compare(E, d1, samples.join('\n') + '\n', preds.join('\n') + '\n', 'random');

  // 2) the bundled sample's inline-RLE samples
  const sampleLines = fs.readFileSync(path.join(sampleDir, 'samples.jsonl'), 'utf8').trim().split('\n')
    .filter(l => JSON.parse(l).gt.masks.every(m => typeof m !== 'string'));
  check(sampleLines.length >= 5, `bundled sample: only ${sampleLines.length} inline-RLE samples`);
  const kept = new Set(sampleLines.map(l => JSON.parse(l).id));
  const predLines = fs.readFileSync(path.join(sampleDir, 'predictions.jsonl'), 'utf8').trim().split('\n')
    .filter(l => kept.has(JSON.parse(l).id));
  const d2 = path.join(tmp, 'sample'); fs.mkdirSync(d2);
  compare(E, d2, sampleLines.join('\n') + '\n', predLines.join('\n') + '\n', 'sample');

  // 3) a bad line is reported with its line number
  const bad = JSON.parse(E.evalJsonl(samples.join('\n'), preds[0] + '\n{"id": "r1", "masks": [\n', 'zero'));
  check(bad.error && bad.error.includes('predictions:2') && bad.error.includes('parse_error'), `bad line error: ${bad.error}`);

  console.log(`${passed} passed, ${failed} failed`);
  process.exit(failed ? 1 : 0);
});
