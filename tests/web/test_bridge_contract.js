// test_bridge_contract.js - the browser bridge (web/studio/bridge.js) feeds and reads SAM's decoder with
// exactly the names of the engine's table (engine/include/aff/sam_contract.h, as the JSON the studio
// bundle carries), and spells none of them itself.
// usage: node test_bridge_contract.js BRIDGE_JS WRITE_SAM_CONTRACT_BIN TMP_DIR [WASM_BUNDLE_JSON]
//  1) the native write_sam_contract tool writes sam_contract.json (and, when the wasm bundle's copy exists,
//     it must be byte-identical: the same table compiled by em++);
//  2) no string literal of bridge.js contains a decoder tensor name of the table;
//  3) bridge.js runs in a node vm against stand-ins for fetch, the review server and ONNX Runtime Web,
//     whose fake decoder has the table's inputs (in reverse order) and outputs; for each contract
//     (sam, sam2) one samDecode must feed exactly the table's inputs with the prompt, mask and embedding
//     tensors in the right shapes, and return the table's low-res output and scores (never SAM 1's
//     full-size `masks`, which is given different values on purpose).
'use strict';
const fs = require('fs');
const path = require('path');
const vm = require('vm');
const { execFileSync } = require('child_process');

const [bridgeJs, writerBin, tmpDir, wasmJson] = process.argv.slice(2);
let passed = 0, failed = 0;
function check(cond, what, detail) {
  if (cond) passed++;
  else { failed++; console.log('FAIL ' + what + (detail !== undefined ? ': ' + detail : '')); }
}

fs.mkdirSync(tmpDir, { recursive: true });
const jsonPath = path.join(tmpDir, 'sam_contract.json');
fs.rmSync(jsonPath, { force: true });
execFileSync(writerBin, [jsonPath]);
const jsonText = fs.readFileSync(jsonPath, 'utf8');
const table = JSON.parse(jsonText);
check(table.format === 'affordance-sam-contract' && table.version === 1, 'the table has its format and version');
if (wasmJson && fs.existsSync(wasmJson))
  check(fs.readFileSync(wasmJson, 'utf8') === jsonText, 'the wasm bundle\'s sam_contract.json equals the native one');
else console.log('note: no wasm bundle copy at ' + wasmJson + ' (build the wasm studio to compare it)');

// 2) No decoder tensor name spelled in bridge.js's string literals.
const src = fs.readFileSync(bridgeJs, 'utf8');
const code = src.split('\n').filter((l) => !/^\s*\/\//.test(l)).join('\n');
const literals = code.match(/'(?:[^'\\\n]|\\.)*'|"(?:[^"\\\n]|\\.)*"|`(?:[^`\\]|\\.)*`/g) || [];
const names = new Set();
for (const c of Object.values(table.contracts))
  for (const p of c.decoder.inputs.concat(c.decoder.outputs)) names.add(p.name);
check(names.size >= 9, 'the table names at least 9 decoder tensors', names.size);
check(literals.length > 50, 'bridge.js string literals found', literals.length);
for (const n of names) {
  const word = new RegExp('(^|[^A-Za-z0-9_])' + n + '([^A-Za-z0-9_]|$)');
  const hits = literals.filter((lit) => word.test(lit.slice(1, -1)));
  check(hits.length === 0, 'bridge.js spells no decoder tensor name: ' + n, hits.join(' | '));
}

// 3) bridge.js in a vm.
function runContract(contractName) {
  const dec = table.contracts[contractName].decoder;
  const LOW = table.low_res;
  const W = 640, H = 480, C = 3;
  const byRole = (ports, role) => ports.filter((p) => p.role === role);
  // The embedding: the decoder's embedding inputs, shapes from the table (free sizes as 1).
  const embPorts = byRole(dec.inputs, 'embedding');
  let offset = 0;
  const meta = { tensors: [] };
  for (const p of embPorts) {
    const shape = p.shape.map((d) => (d < 0 ? 1 : d));
    const count = shape.reduce((a, b) => a * b, 1);
    meta.tensors.push({ name: p.name, shape: shape, offset: offset, bytes: count * 4 });
    offset += count * 4;
  }
  const body = new Float32Array(offset / 4);
  for (let i = 0; i < body.length; ++i) body[i] = (i % 7) - 3;
  const responses = {
    '/api/info': { json: { sam: { contract: contractName, decoder: '/api/model/decoder.onnx' } } },
    'sam_contract.json': { text: jsonText },
    '/api/model/decoder.onnx': { bytes: new Uint8Array([1, 2, 3]) },
    '/api/embedding?image=x': { bytes: new Uint8Array(body.buffer), headers: { 'X-Affordance-Embedding': JSON.stringify(meta) } },
  };
  const fetched = [];
  function fakeFetch(url) {
    const key = String(url).replace(/[?&]token=[^&]*/, '').replace(/^https?:\/\/[^/]+/, '');
    fetched.push(key);
    const r = responses[key];
    if (!r) return Promise.resolve({ ok: false, status: 404, text: async () => 'no ' + key, headers: { get: () => null },
                                     arrayBuffer: async () => new ArrayBuffer(0) });
    const bytes = r.bytes || new TextEncoder().encode(r.text !== undefined ? r.text : JSON.stringify(r.json));
    return Promise.resolve({
      ok: true, status: 200,
      headers: { get: (h) => (r.headers && r.headers[h]) || null },
      arrayBuffer: async () => bytes.slice().buffer,
      text: async () => new TextDecoder().decode(bytes),
      json: async () => JSON.parse(new TextDecoder().decode(bytes)),
    });
  }
  class Tensor {
    constructor(type, data, dims) { this.type = type; this.data = data; this.dims = dims; }
  }
  let fed = null;
  const outputs = {};
  for (const p of dec.outputs) {
    const dims = p.role === 'scores' ? [1, C] : p.role === 'low_res' ? [1, C, LOW, LOW] : [1, C, H, W];
    const n = dims.reduce((a, b) => a * b, 1);
    const data = new Float32Array(n);
    const base = p.role === 'scores' ? 0.25 : p.role === 'low_res' ? 5 : -9;  // full_res: other values
    for (let i = 0; i < n; ++i) data[i] = base + (p.role === 'scores' ? i * 0.25 : 0);
    outputs[p.name] = new Tensor('float32', data, dims);
  }
  const session = {
    inputNames: dec.inputs.map((p) => p.name).reverse(),
    outputNames: dec.outputs.map((p) => p.name),
    inputMetadata: dec.inputs.map((p) => ({ name: p.name, type: 'float32' })),
    run: async (feeds) => { fed = feeds; return outputs; },
  };
  const ort = { env: { wasm: {} }, Tensor: Tensor, InferenceSession: { create: async () => session } };
  const ctx = {
    location: { search: '?token=t0', href: 'http://127.0.0.1:1/index.html' },
    URLSearchParams, URL, TextDecoder, TextEncoder, Promise, JSON, Math, Object, Array, Map, Set, Error,
    Float32Array, Int32Array, BigInt64Array, BigInt, Uint8Array, ArrayBuffer, String, Number,
    fetch: fakeFetch, performance: { now: () => Date.now() }, setTimeout: () => 0, console: console, ort: ort,
  };
  ctx.window = ctx;
  vm.createContext(ctx);
  vm.runInContext(src, ctx, { filename: bridgeJs });
  const req = { embeddingPath: '/api/embedding?image=x', pointCoords: new Float32Array([10, 20, 30, 40]),
                pointLabels: new Float32Array([1, 0]), maskInput: null, width: W, height: H };
  return ctx.affBridge.samDecode(req).then((r) => {
    const want = dec.inputs.map((p) => p.name).sort();
    check(fed !== null, contractName + ': the decoder ran');
    if (!fed) return;
    check(JSON.stringify(Object.keys(fed).sort()) === JSON.stringify(want), contractName + ': feeds are the table\'s inputs',
          JSON.stringify(Object.keys(fed).sort()) + ' vs ' + JSON.stringify(want));
    const one = (role) => byRole(dec.inputs, role)[0];
    check(JSON.stringify(fed[one('points').name].dims) === '[1,2,2]', contractName + ': points [1, N, 2]');
    check(JSON.stringify(Array.from(fed[one('points').name].data)) === '[10,20,30,40]', contractName + ': the points are the request\'s');
    check(JSON.stringify(fed[one('labels').name].dims) === '[1,2]', contractName + ': labels [1, N]');
    check(JSON.stringify(fed[one('prev_mask').name].dims) === JSON.stringify([1, 1, LOW, LOW]), contractName + ': prev mask [1,1,256,256]');
    check(fed[one('has_prev_mask').name].data[0] === 0, contractName + ': no previous mask');
    if (one('image_size'))
      check(JSON.stringify(Array.from(fed[one('image_size').name].data)) === JSON.stringify([H, W]), contractName + ': image size (H, W)');
    for (const p of embPorts) {
      check(fed[p.name] && JSON.stringify(fed[p.name].dims) === JSON.stringify(meta.tensors.find((t) => t.name === p.name).shape),
            contractName + ': embedding ' + p.name + ' fed with its shape');
    }
    check(r.candidates === C, contractName + ': 3 candidates', r.candidates);
    check(r.lowRes.length === C * LOW * LOW && r.lowRes[0] === 5 && r.lowRes[r.lowRes.length - 1] === 5,
          contractName + ': the low-res logits are the table\'s low-res output');
    check(JSON.stringify(Array.from(r.scores)) === '[0.25,0.5,0.75]', contractName + ': the scores', JSON.stringify(Array.from(r.scores)));
    check(fetched.indexOf('sam_contract.json') >= 0, contractName + ': the bridge fetched sam_contract.json');
  }, (e) => check(false, contractName + ': samDecode', e.message));
}

(async () => {
  await runContract('sam');
  await runContract('sam2');
  console.log(passed + ' passed, ' + failed + ' failed');
  process.exit(failed ? 1 : 0);
})();
