// test_studio.js - the review studio end to end in a real browser: `affordance review` (a real server
// process on a copy of assets/sample, GrabCut predictions, the tiny analytic SAM 2 test models from
// tools/gen_test_models.py), the wasm studio (web/studio, the bundle `affordance review --web` serves) in
// Debian's Chromium driven by playwright-core. The studio publishes its state as JSON
// (window.__studio.state, shared/studio/app.h); keys are the ones app.h lists.
//
// usage: node tests/web/test_studio.js --affordance build/bin/affordance --bundle build/wasm/studio
//          --node-modules build/third_party/node/node_modules --screenshots build/screenshots
//          [--source REPO] [--chromium /usr/lib/chromium/chromium] [--python /usr/bin/python3] [--dpr 2] [--keep]
//
// Checks (each printed PASS / FAIL; exit 1 when any fails): the app becomes ready with the 15 samples;
// D / A / N navigation; Y / X / F decisions reach the server's journal and the state; I then Y makes an
// item decision; the SAM tool (S, drag a box) decodes to the box (the test decoder's mask IS the box, to
// within a pixel of the model plus one screen pixel of the drag), candidates 1-3, undo of a click, Enter
// saves a mask that decodes to that box; a reload shows the same decisions; kill -9 and a restart lose
// none; POST /api/export writes what `affordance export` writes. Then a SECOND server WITHOUT --sam:
// the SAM tool runs GrabCut in the browser (OpenCV core + imgproc for wasm, tools/build_opencv_wasm.sh):
// a box dragged over an answer item's box gives a non-empty mask inside the box that is not the box
// itself, and Enter saves it with mask_source "grabcut" (a bundle built without OpenCV for wasm must say
// so instead: sam.available false, the reason naming tools/build_opencv_wasm.sh). Screenshots of the
// main views go to --screenshots (look at them).
'use strict';
const fs = require('fs');
const path = require('path');
const H = require('./studio_harness.js');

const args = H.parseArgs(process.argv.slice(2), {
  source: path.resolve(__dirname, '..', '..'),
  chromium: '/usr/lib/chromium/chromium',
  python: '/usr/bin/python3',
});
for (const k of ['affordance', 'bundle', 'screenshots']) {
  if (!args[k]) { console.error('test_studio.js: --' + k + ' is required (see the usage at the top of the file)'); process.exit(2); }
}
if (!fs.existsSync(path.join(args.bundle, 'index.html')) || !fs.existsSync(path.join(args.bundle, 'studio.wasm'))) {
  console.error('test_studio.js: no studio bundle in ' + args.bundle + ' (index.html, studio.wasm): build the wasm ' +
                'studio first (tools/build.sh wasm, or cmake --build build/wasm --target affordance_studio)');
  process.exit(1);
}

const results = [];
function check(name, ok, detail) {
  results.push({ name: name, ok: !!ok });
  console.log((ok ? 'PASS ' : 'FAIL ') + name + (detail ? '  (' + detail + ')' : ''));
  return !!ok;
}
// A step that may throw (a timeout, a missing feature): recorded as a failure, the test goes on.
async function step(name, fn) {
  try { await fn(); }
  catch (e) { check(name, false, String(e && e.message ? e.message : e).split('\n').slice(0, 6).join(' | ')); }
}

const tmp = H.mkTemp('aff-studio-test-');
const data = path.join(tmp, 'data');
const pred = path.join(tmp, 'pred.jsonl');
const models = path.join(tmp, 'models');
fs.mkdirSync(args.screenshots, { recursive: true });

let server = null, browser = null, server2 = null;

function serverArgs(port) {
  return ['--data', data, '--pred', pred, '--sam', 'sam2:' + path.join(models, 'sam2_encoder.onnx') + ',' +
          path.join(models, 'sam2_decoder.onnx'), '--cache', path.join(tmp, 'cache'), '--port', String(port),
          '--web', args.bundle, '--quiet'];
}

async function decisions() { return (await H.api(server.origin, 'GET', '/api/decisions')).decisions; }
async function waitDecision(what, pred, timeoutMs) {
  const t0 = Date.now();
  for (;;) {
    const ds = await decisions();
    const hit = ds.filter(pred);
    if (hit.length) return hit[hit.length - 1];
    if (Date.now() - t0 > (timeoutMs || 8000))
      throw new Error('no journal line for ' + what + ' after ' + (timeoutMs || 8000) + ' ms; journal: ' +
                      JSON.stringify(ds.map((d) => [d.seq, d.id, d.item, d.verdict])));
    await new Promise((r) => setTimeout(r, 50));
  }
}

async function tap(page, key, modifiers) {
  await H.press(page, key, modifiers);
  await H.frames(page, 1);
}

async function goTo(page, index) {
  for (let i = 0; i < 40; i++) {
    const s = await H.state(page);
    if (s.current.index === index) return s;
    await tap(page, s.current.index < index ? 'd' : 'a');
  }
  throw new Error('could not navigate to sample index ' + index);
}

async function shot(page, name) {
  const file = path.join(args.screenshots, name + '.png');
  await page.screenshot({ path: file });
  console.log('screenshot ' + file);
}

function maskInfo(rle) {
  return JSON.parse(H.run(args.affordance, ['mask', 'info', '--rle', JSON.stringify(rle)]));
}

// Every file of an export folder (images/ excepted: links or copies of the dataset's images).
function listFiles(dir, rel) {
  let out = [];
  for (const e of fs.readdirSync(path.join(dir, rel || ''), { withFileTypes: true })) {
    const r = path.join(rel || '', e.name);
    if (!rel && e.name === 'images') continue;
    if (e.isDirectory()) out = out.concat(listFiles(dir, r));
    else out.push(r);
  }
  return out.sort();
}
// JSON content without what legitimately differs between two runs (times, the output folder, the command).
const VOLATILE = /^(time|time_ms|date|date_created|created|generated|generated_at|elapsed|elapsed_s|seconds|duration|duration_s|out|output|command|argv)$/;
function normalise(v, outDir) {
  if (Array.isArray(v)) return v.map((x) => normalise(x, outDir));
  if (v && typeof v === 'object') {
    const o = {};
    for (const k of Object.keys(v).sort()) if (!VOLATILE.test(k)) o[k] = normalise(v[k], outDir);
    return o;
  }
  if (typeof v === 'string' && outDir) return v.split(outDir).join('<out>');
  return v;
}
function readJsonish(file, outDir) {
  const text = fs.readFileSync(file, 'utf8');
  if (file.endsWith('.jsonl')) return text.split('\n').filter((l) => l.trim()).map((l) => normalise(JSON.parse(l), outDir));
  if (file.endsWith('.json')) return normalise(JSON.parse(text), outDir);
  return text;
}

async function main() {
  // ---- fixtures: a dataset copy, GrabCut predictions with masks, the tiny SAM 2 models --------------------
  fs.cpSync(path.join(args.source, 'assets', 'sample'), data, { recursive: true });
  fs.rmSync(path.join(data, 'review'), { recursive: true, force: true });
  H.run(args.affordance, ['segment', '--data', data, '--pred', path.join(data, 'predictions.jsonl'),
                          '--segmenter', 'grabcut', '--out', pred, '--quiet', '--threads', '2']);
  H.run(args.python, [path.join(args.source, 'tools', 'gen_test_models.py'), models]);

  server = await H.startServer(args.affordance, serverArgs(0), 30000);
  console.log('server ' + server.url);
  const pw = H.requirePlaywright(args.node_modules);
  browser = await H.launchBrowser(pw, args.chromium, { width: 1400, height: 860 }, args.dpr ? +args.dpr : 1);
  const page = browser.page;

  const rows = (await H.api(server.origin, 'GET', '/api/samples')).rows;
  check('the server lists the 15 samples', rows.length === 15, rows.length + ' rows');
  const t0 = Date.now();
  await page.goto(server.url);
  let st = await H.waitState(page, 'state.ready', (s) => s.ready === true, 30000);
  const timing = await page.evaluate(() => window.__studioTiming);
  console.log('ready ' + (Date.now() - t0) + ' ms after navigation; first frame at ' +
              Math.round(timing.firstFrame) + ' ms of page time');
  check('the studio becomes ready with 15 samples', st.samples === 15 && st.error === '',
        'samples ' + st.samples + ', error "' + st.error + '"');
  check('it opens on the first sample', st.current && st.current.id === rows[0].id, st.current && st.current.id);
  await H.waitState(page, 'the first sample loaded', (s) => s.view.image_size[0] > 0 && s.view.texture_size[0] > 0 &&
                    !s.current.loading, 10000).catch(() => {});
  await H.frames(page, 2);
  await shot(page, 'studio_main');

  // ---- navigation and decisions ---------------------------------------------------------------------------
  await step('D / A navigation', async () => {
    await tap(page, 'd');
    await H.waitState(page, 'current = ' + rows[1].id, (s) => s.current.id === rows[1].id, 5000);
    await tap(page, 'd');
    await H.waitState(page, 'current = ' + rows[2].id, (s) => s.current.id === rows[2].id, 5000);
    await tap(page, 'a');
    st = await H.waitState(page, 'current = ' + rows[1].id, (s) => s.current.id === rows[1].id, 5000);
    check('D / A navigation', st.current.id === rows[1].id);
  });

  const verdictKeys = [['y', 'accept'], ['x', 'reject'], ['f', 'needs_fix']];
  for (let k = 0; k < verdictKeys.length; k++) {
    const [key, verdict] = verdictKeys[k];
    const idx = 1 + k;
    await step(key.toUpperCase() + ' -> ' + verdict, async () => {
      await goTo(page, idx);
      await tap(page, key);
      const d = await waitDecision(rows[idx].id + ' ' + verdict,
                                   (d) => d.id === rows[idx].id && d.item === -1 && d.verdict === verdict);
      const s = await H.waitState(page, 'decided >= ' + (k + 1), (s) => s.decided >= k + 1, 5000);
      await goTo(page, idx);
      const s2 = await H.waitState(page, 'sample_verdict ' + verdict, (s) => s.current.sample_verdict === verdict, 5000);
      check(key.toUpperCase() + ' -> ' + verdict + ' in the journal and the state',
            d.seq > 0 && s.decided >= k + 1 && s2.current.sample_verdict === verdict,
            'seq ' + d.seq + ', decided ' + s.decided);
    });
  }

  await step('N -> next undecided', async () => {
    await goTo(page, 0);
    await tap(page, 'n');
    // rows 1..3 are decided now; row 0 is where we stand.
    const s = await H.waitState(page, 'current = ' + rows[4].id, (s) => s.current.id === rows[4].id, 5000);
    check('N jumps over decided samples to the next undecided', s.current.id === rows[4].id, s.current.id);
  });

  const itemIdx = rows.findIndex((r, i) => i >= 4 && r.items >= 1);
  await step('I then Y: an item decision', async () => {
    if (itemIdx < 0) throw new Error('no sample with answer items at index >= 4');
    await goTo(page, itemIdx);
    await tap(page, 'i');
    await H.waitState(page, 'selection 0', (s) => s.current.selection === 0, 5000);
    await tap(page, 'y');
    const d = await waitDecision(rows[itemIdx].id + ' item 0 accept',
                                 (d) => d.id === rows[itemIdx].id && d.item === 0 && d.verdict === 'accept');
    await goTo(page, itemIdx);
    const s = await H.waitState(page, 'items[0].verdict accept',
                                (s) => s.current.items[0] && s.current.items[0].verdict === 'accept', 5000);
    check('I then Y accepts answer item 0 (journal and state)', d.item === 0 && s.current.items[0].verdict === 'accept',
          rows[itemIdx].id);
  });

  // ---- the SAM tool ---------------------------------------------------------------------------------------
  const samIdx = rows.findIndex((r, i) => i > Math.max(4, itemIdx));
  let saved = null;   // {id, info, box}
  await step('SAM tool', async () => {
    await goTo(page, samIdx);
    await H.waitState(page, 'sam.available', (s) => s.sam.available === true, 10000);
    await H.waitState(page, 'selection -1', (s) => s.current.selection === -1, 2000).catch(() => {});
    await tap(page, 's');
    let s = await H.waitState(page, 'tool sam', (s) => s.tool === 'sam', 5000);
    const [x0, y0, x1, y1] = s.view.image_screen;
    const [W, Hh] = s.view.image_size;
    const k = (x1 - x0) / W;   // screen pixels per image pixel
    const box = [Math.round(0.30 * W), Math.round(0.34 * Hh), Math.round(0.64 * W), Math.round(0.72 * Hh)];
    const sx = (x) => x0 + (x + 0.5) * k, sy = (y) => y0 + (y + 0.5) * (y1 - y0) / Hh;
    const predArea = s.current.mask_area;
    await page.mouse.move(sx(box[0]), sy(box[1]));
    await H.frames(page, 2);
    await page.mouse.down();
    await H.frames(page, 2);
    for (let i = 1; i <= 8; i++) {
      await page.mouse.move(sx(box[0]) + (sx(box[2]) - sx(box[0])) * i / 8, sy(box[1]) + (sy(box[3]) - sy(box[1])) * i / 8);
      await H.frames(page, 1);
    }
    await page.mouse.up();
    s = await H.waitState(page, 'a decoded box', (s) => !s.sam.busy && s.sam.candidates.length > 0, 30000);
    check('SAM decode without error', s.sam.last_error === '', s.sam.last_error);
    // The test decoder's mask is the box to within a pixel of the model; the drag adds up to one screen pixel.
    const bw = box[2] - box[0] + 1, bh = box[3] - box[1] + 1, area = bw * bh;
    const side = 1 + 1 / k;
    const tol = Math.ceil(2 * (bw + bh) * side + 4 * side * side);
    check('the SAM edit is the dragged box', Math.abs(s.sam.edit_area - area) <= tol,
          'edit_area ' + s.sam.edit_area + ', box ' + JSON.stringify(box) + ' area ' + area + ' +- ' + tol);
    const best = s.sam.candidates.indexOf(Math.max.apply(null, s.sam.candidates));
    check('3 candidates, the best chosen', s.sam.candidates.length === 3 && s.sam.chosen === best,
          'scores ' + JSON.stringify(s.sam.candidates) + ', chosen ' + s.sam.chosen);
    await shot(page, 'studio_sam');
    // Candidate 3 is the box grown, 1 the box shrunk (tools/gen_test_models.py), by 2 low-res pixels a side.
    await tap(page, '3');
    const s3 = await H.waitState(page, 'chosen 2', (s) => s.sam.chosen === 2, 5000);
    await tap(page, '1');
    const s1 = await H.waitState(page, 'chosen 0', (s) => s.sam.chosen === 0, 5000);
    check('candidate keys 1 / 3 pick the shrunk / grown masks',
          s3.sam.edit_area > area + tol && s1.sam.edit_area < area - tol,
          'areas ' + s1.sam.edit_area + ' < ' + area + ' < ' + s3.sam.edit_area);
    await tap(page, '2');
    s = await H.waitState(page, 'chosen 1', (s) => s.sam.chosen === 1, 5000);
    const boxEdit = s.sam.edit_area;
    // A positive click inside the box refines (previous logits fed back); Ctrl+Z takes it back.
    const clicks0 = s.sam.clicks;
    await page.mouse.click(sx((box[0] + box[2]) >> 1), sy((box[1] + box[3]) >> 1));
    s = await H.waitState(page, 'one more click decoded', (s) => s.sam.clicks === clicks0 + 1 && !s.sam.busy, 15000);
    check('a refining click inside the box keeps the box (the test decoder adds the fed-back logits)',
          Math.abs(s.sam.edit_area - area) <= tol && s.sam.last_error === '', 'edit_area ' + s.sam.edit_area);
    await tap(page, 'z', ['Control']);
    s = await H.waitState(page, 'the click undone', (s) => s.sam.clicks === clicks0 && !s.sam.busy, 15000);
    check('Ctrl+Z undoes the last click', s.sam.clicks === clicks0);
    await tap(page, 'Enter');
    const d = await waitDecision(rows[samIdx].id + ' with a mask', (d) => d.id === rows[samIdx].id && d.mask, 8000);
    const info = maskInfo(d.mask);
    const e = Math.ceil(side);
    const boxOk = Math.abs(info.box[0] - box[0]) <= e && Math.abs(info.box[1] - box[1]) <= e &&
                  Math.abs(info.box[2] - box[2]) <= e && Math.abs(info.box[3] - box[3]) <= e;
    check('Enter saves the mask: an accept whose RLE decodes to the box',
          d.verdict === 'accept' && boxOk && Math.abs(info.area - area) <= tol,
          'verdict ' + d.verdict + ', source ' + d.mask_source + ', box ' + JSON.stringify(info.box) + ' vs ' +
          JSON.stringify(box) + ', area ' + info.area + ' (edit ' + boxEdit + ')');
    s = await H.waitState(page, 'mask_area = the saved mask', (s) => s.current.mask_area === info.area, 5000);
    check('the saved mask replaces the prediction on screen', s.current.mask_area === info.area &&
          s.current.mask_area !== predArea, 'prediction ' + predArea + ' -> ' + s.current.mask_area);
    saved = { id: rows[samIdx].id, index: samIdx, info: info };
    await tap(page, 'Escape');
  });

  await step('overlay and help screenshots', async () => {
    const before = (await H.state(page)).overlay.diff;
    await tap(page, 'v');
    await H.waitState(page, 'overlay.diff toggled', (s) => s.overlay.diff === !before, 3000);
    await shot(page, 'studio_diff');
    await tap(page, 'v');
    await tap(page, 'h');
    await H.waitState(page, 'help shown', (s) => s.help === true, 3000);
    await shot(page, 'studio_help');
    await tap(page, 'h');
    await H.waitState(page, 'help hidden', (s) => s.help === false, 3000);
    check('V toggles the difference view, H the help overlay', true);
  });

  // ---- nothing is lost: reload, kill -9, restart ----------------------------------------------------------
  const summary = (ds) => JSON.stringify(ds.map((d) => [d.seq, d.id, d.item, d.verdict, d.mask ? d.mask.counts : null]));
  const journalBefore = summary(await decisions());
  const decidedBefore = (await H.state(page)).decided;
  await step('reload', async () => {
    await page.reload();
    const s = await H.waitState(page, 'ready after reload', (s) => s.ready === true, 30000);
    await H.waitState(page, 'decided = ' + decidedBefore, (s) => s.decided === decidedBefore, 5000);
    await goTo(page, 1);
    const s1 = await H.waitState(page, rows[1].id + ' accepted', (s) => s.current.sample_verdict === 'accept', 5000);
    check('a reload shows the same decisions', s.ready && s1.current.sample_verdict === 'accept',
          'decided ' + decidedBefore);
  });

  await step('kill -9 and restart', async () => {
    const port = server.port;
    await H.stopServer(server, 'SIGKILL');
    try { server = await H.startServer(args.affordance, serverArgs(port), 30000); }
    catch (e) { server = await H.startServer(args.affordance, serverArgs(0), 30000); }
    const after = summary(await decisions());
    check('kill -9 and a restart keep every decision (the journal)', after === journalBefore,
          (await decisions()).length + ' lines');
    await page.goto(server.url);
    await H.waitState(page, 'ready after restart', (s) => s.ready === true, 30000);
    const s = await H.waitState(page, 'decided = ' + decidedBefore, (s) => s.decided === decidedBefore, 5000);
    let maskOk = true;
    if (saved) {
      await goTo(page, saved.index);
      const sm = await H.waitState(page, 'the saved mask shown', (s) => s.current.mask_area === saved.info.area, 5000);
      maskOk = sm.current.mask_area === saved.info.area;
    }
    check('after the restart the studio shows the same decisions and the saved mask', s.decided === decidedBefore && maskOk);
  });

  // ---- export ---------------------------------------------------------------------------------------------
  await step('export', async () => {
    const uiOut = path.join(tmp, 'export-ui'), cliOut = path.join(tmp, 'export-cli');
    const report = await H.api(server.origin, 'POST', '/api/export', { format: 'coco', out: uiOut });
    H.run(args.affordance, ['export', '--data', data, '--pred', pred, '--format', 'coco', '--out', cliOut, '--quiet']);
    const a = listFiles(uiOut), b = listFiles(cliOut);
    check('POST /api/export writes the same files as affordance export', JSON.stringify(a) === JSON.stringify(b),
          'ui ' + JSON.stringify(a) + ', cli ' + JSON.stringify(b));
    const diff = [];
    for (const f of a) {
      if (!b.includes(f)) continue;
      const x = JSON.stringify(readJsonish(path.join(uiOut, f), uiOut));
      const y = JSON.stringify(readJsonish(path.join(cliOut, f), cliOut));
      if (x !== y) diff.push(f);
    }
    check('... with the same content (times and the output folder aside)', diff.length === 0, diff.join(', '));
    if (saved && fs.existsSync(path.join(uiOut, 'instances.json'))) {
      const coco = JSON.parse(fs.readFileSync(path.join(uiOut, 'instances.json'), 'utf8'));
      const anns = (coco.annotations || []).filter((an) => an.sample_id === saved.id);  // docs/formats.md
      check('the export holds the SAM-fixed mask', anns.some((an) => an.area === saved.info.area),
            'areas ' + JSON.stringify(anns.map((an) => an.area)) + ' vs ' + saved.info.area + '; report ' +
            JSON.stringify(report).slice(0, 200));
    }
  });

  // ---- no SAM model: GrabCut in the browser ----------------------------------------------------------------
  await step('GrabCut without a SAM model', async () => {
    const data2 = path.join(tmp, 'data-nosam');
    fs.cpSync(path.join(args.source, 'assets', 'sample'), data2, { recursive: true });
    fs.rmSync(path.join(data2, 'review'), { recursive: true, force: true });
    server2 = await H.startServer(args.affordance, ['--data', data2, '--pred', pred, '--cache', path.join(tmp, 'cache2'),
                                                    '--port', '0', '--web', args.bundle, '--quiet'], 30000);
    await page.goto(server2.url);
    await H.waitState(page, 'ready (no SAM)', (s) => s.ready === true, 30000);
    const rows2 = (await H.api(server2.origin, 'GET', '/api/samples')).rows;
    const gi = rows2.findIndex((r) => r.items >= 1);
    if (gi < 0) throw new Error('no sample with answer items');
    await goTo(page, gi);
    let s = await H.waitState(page, 'the sample loaded', (s) => !s.current.loading && s.view.texture_size[0] > 0 &&
                              s.current.items.length > 0 && s.current.items[0].box, 10000);
    if (s.sam.backend !== 'grabcut') {
      check('a bundle without OpenCV for wasm says how to get GrabCut',
            s.sam.available === false && /build_opencv_wasm\.sh/.test(s.sam.reason),
            'backend ' + s.sam.backend + ', reason "' + s.sam.reason + '"');
      console.log('SKIP the GrabCut checks: this bundle has no OpenCV for wasm (run tools/build_opencv_wasm.sh)');
      return;
    }
    check('without --sam the SAM tool says GrabCut', s.sam.available === true && s.sam.contract === null,
          'reason "' + s.sam.reason + '"');
    const W = s.view.image_size[0], Hh = s.view.image_size[1];
    const it = s.current.items[0].box.map((v) => Math.round(v));
    const box = [Math.max(0, it[0]), Math.max(0, it[1]), Math.min(W - 1, it[2]), Math.min(Hh - 1, it[3])];
    await tap(page, 's');
    s = await H.waitState(page, 'tool sam', (s) => s.tool === 'sam', 5000);
    // The whole sample is selected (no seed): drag the item's box.
    const [x0, y0, x1, y1] = s.view.image_screen;
    const kx = (x1 - x0) / W, ky = (y1 - y0) / Hh;
    const sx = (x) => x0 + (x + 0.5) * kx, sy = (y) => y0 + (y + 0.5) * ky;
    await page.mouse.move(sx(box[0]), sy(box[1]));
    await H.frames(page, 2);
    await page.mouse.down();
    await H.frames(page, 2);
    for (let i = 1; i <= 8; i++) {
      await page.mouse.move(sx(box[0]) + (sx(box[2]) - sx(box[0])) * i / 8, sy(box[1]) + (sy(box[3]) - sy(box[1])) * i / 8);
      await H.frames(page, 1);
    }
    await page.mouse.up();
    s = await H.waitState(page, 'GrabCut done', (s) => !s.sam.busy && s.sam.steps > 0 && (s.sam.chosen === 0 || s.sam.last_error !== ''), 30000);
    check('GrabCut runs in the browser without error', s.sam.last_error === '' && s.sam.backend === 'grabcut' &&
          s.sam.edit_source === 'grabcut', 'error "' + s.sam.last_error + '", source ' + s.sam.edit_source);
    const sent = s.sam.box || [0, 0, -1, -1];
    const bw = sent[2] - sent[0] + 1, bh = sent[3] - sent[1] + 1;
    console.log('GrabCut in the browser: ' + s.sam.decode_ms.toFixed(1) + ' ms (crop + cv::grabCut + scaling back) for a ' +
                bw + 'x' + bh + ' box on ' + rows2[gi].id + ' (' + W + 'x' + Hh + ')');
    check('the GrabCut mask is not empty and is not the whole box', s.sam.edit_area > 0 && s.sam.edit_area < bw * bh,
          'edit_area ' + s.sam.edit_area + ', box ' + JSON.stringify(sent) + ' (' + bw * bh + ' px)');
    await shot(page, 'studio_grabcut');
    // A positive click in the box's centre: box + seed, on the image already decoded for the first run.
    const area1 = s.sam.edit_area;
    await page.mouse.click(sx((sent[0] + sent[2]) >> 1), sy((sent[1] + sent[3]) >> 1));
    s = await H.waitState(page, 'the click run', (s) => s.sam.clicks === 1 && !s.sam.busy && s.sam.chosen === 0, 30000);
    console.log('GrabCut in the browser with a click (image cached): ' + s.sam.decode_ms.toFixed(1) + ' ms');
    check('a positive click reruns GrabCut with the box and the seed', s.sam.last_error === '' &&
          s.sam.points.length === 1 && s.sam.points[0][2] === 1 && s.sam.box && s.sam.edit_area > 0 &&
          s.sam.edit_area < bw * bh, 'edit_area ' + area1 + ' -> ' + s.sam.edit_area + ', error "' + s.sam.last_error + '"');
    await tap(page, 'Enter');
    const d = await (async () => {
      const t0 = Date.now();
      for (;;) {
        const ds = (await H.api(server2.origin, 'GET', '/api/decisions')).decisions.filter((d) => d.id === rows2[gi].id && d.mask);
        if (ds.length) return ds[ds.length - 1];
        if (Date.now() - t0 > 8000) throw new Error('no journal line with a mask for ' + rows2[gi].id);
        await new Promise((r) => setTimeout(r, 50));
      }
    })();
    const info = maskInfo(d.mask);
    // native/backends/grabcut.h: foreground stays inside the box (no positive clicks here).
    const inside = info.box[0] >= sent[0] && info.box[1] >= sent[1] && info.box[2] <= sent[2] && info.box[3] <= sent[3];
    check('Enter saves the GrabCut mask: inside the box, not the box, mask_source grabcut',
          d.verdict === 'accept' && d.mask_source === 'grabcut' && inside && info.area === s.sam.edit_area &&
          info.area < bw * bh, 'source ' + d.mask_source + ', mask box ' + JSON.stringify(info.box) + ' in ' +
          JSON.stringify(sent) + ', area ' + info.area);
  });
}

main().catch((e) => check('the test ran to its end', false, e && e.stack ? e.stack : String(e)))
  .then(async () => {
    if (browser) {
      const errs = browser.logs.filter((l) => /^(error|pageerror)/.test(l) && !/favicon/.test(l));
      if (errs.length) console.log('browser console errors:\n  ' + errs.slice(0, 20).join('\n  '));
      await browser.close().catch(() => {});
    }
    if (server) {
      if (results.some((r) => !r.ok)) console.log('server stderr:\n' + server.log().slice(-3000));
      await H.stopServer(server);
    }
    if (server2) await H.stopServer(server2);
    if (!args.keep) fs.rmSync(tmp, { recursive: true, force: true });
    else console.log('kept ' + tmp);
    const failed = results.filter((r) => !r.ok);
    console.log((results.length - failed.length) + ' of ' + results.length + ' checks passed');
    process.exit(failed.length || results.length === 0 ? 1 : 0);
  });
