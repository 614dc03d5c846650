// bridge.js - the studio's browser services (window.affBridge), used by web/studio/library_web_host.js on
// behalf of web_host.cpp: HTTP to the review server (docs/review.md) with the page's token, images decoded
// by the browser and downscaled while decoding, and SAM's decoder in ONNX Runtime Web on the server's
// cached embedding. Nothing here touches the wasm heap or GL; every function returns a Promise.
//
// The decoder's inputs and outputs are fed and read by role, from sam_contract.json beside this file: the
// engine's table (engine/include/aff/sam_contract.h), written by the wasm build (web/studio/CMakeLists.txt,
// write_sam_contract.cpp); no tensor name is spelled here. ORT-web with a plain script tag, wasmPaths set,
// one thread (the page is not cross-origin isolated; ref: docs/reference/sam-onnx.md "Runtimes").
(function () {
  'use strict';

  const token = new URLSearchParams(location.search).get('token') || '';
  const EMBEDDINGS_KEPT = 3;       // images whose embeddings stay in memory (16 MiB each for SAM 2)

  function withToken(url) {
    if (!token) return url;
    return url + (url.indexOf('?') >= 0 ? '&' : '?') + 'token=' + encodeURIComponent(token);
  }
  function absolute(rel) { return new URL(withToken(rel), location.href).href; }
  function headers(extra) {
    const h = Object.assign({}, extra || {});
    if (token) h['X-Affordance-Token'] = token;
    return h;
  }
  function message(e) { return (e && e.message) ? e.message : String(e); }

  // The server's error object ({"error": {"code", "message"}}) as text, else the body's start.
  async function errorText(res) {
    let text = '';
    try { text = await res.text(); } catch (e) { return ''; }
    try {
      const j = JSON.parse(text);
      if (j && j.error) return (j.error.message || '') + (j.error.code ? ' [' + j.error.code + ']' : '');
    } catch (e) { /* not JSON */ }
    return text.slice(0, 200);
  }

  // ---- HTTP -------------------------------------------------------------------------------------------
  async function http(method, path, body) {
    let res;
    try {
      res = await fetch(path, {
        method: method,
        headers: headers(body != null ? { 'Content-Type': 'application/json' } : {}),
        body: body != null ? body : undefined,
        cache: 'no-store',
      });
    } catch (e) {
      return { status: 0, bytes: new Uint8Array(0), error: method + ' ' + path + ': ' + message(e) +
               ' (is `affordance review` still running?)' };
    }
    const bytes = new Uint8Array(await res.arrayBuffer());
    return { status: res.status, bytes: bytes, error: '' };
  }

  // ---- images -----------------------------------------------------------------------------------------
  // The stored size of a PNG / JPEG / GIF / BMP from its header, so that the decode can be asked for the
  // downscaled size directly; null when unknown (then the image is decoded, then resized).
  async function sniffSize(blob) {
    const b = new Uint8Array(await blob.slice(0, Math.min(blob.size, 1 << 18)).arrayBuffer());
    const be16 = (i) => (b[i] << 8) | b[i + 1];
    const be32 = (i) => ((b[i] << 24) >>> 0) + (b[i + 1] << 16) + (b[i + 2] << 8) + b[i + 3];
    const le16 = (i) => b[i] | (b[i + 1] << 8);
    const le32 = (i) => (b[i] | (b[i + 1] << 8) | (b[i + 2] << 16) | (b[i + 3] << 24));
    if (b.length >= 24 && b[0] === 0x89 && b[1] === 0x50 && b[2] === 0x4e && b[3] === 0x47)
      return { w: be32(16), h: be32(20) };
    if (b.length >= 10 && b[0] === 0x47 && b[1] === 0x49 && b[2] === 0x46) return { w: le16(6), h: le16(8) };
    if (b.length >= 26 && b[0] === 0x42 && b[1] === 0x4d) return { w: le32(18), h: Math.abs(le32(22)) };
    if (b.length >= 4 && b[0] === 0xff && b[1] === 0xd8) {
      let i = 2;
      while (i + 9 < b.length) {
        if (b[i] !== 0xff) { i++; continue; }
        const m = b[i + 1];
        if (m === 0xff) { i++; continue; }
        if (m === 0xd8 || m === 0x01 || (m >= 0xd0 && m <= 0xd7)) { i += 2; continue; }
        if (m >= 0xc0 && m <= 0xcf && m !== 0xc4 && m !== 0xc8 && m !== 0xcc)
          return { w: be16(i + 7), h: be16(i + 5) };
        i += 2 + be16(i + 2);
      }
    }
    return null;
  }

  function fit(w, h, maxSide) {
    const s = Math.min(1, maxSide / Math.max(w, h));
    return [Math.max(1, Math.round(w * s)), Math.max(1, Math.round(h * s))];
  }

  // -> {bitmap, width, height (the bitmap's), imageWidth, imageHeight (the file's)}
  async function loadImage(path, maxSide) {
    let res;
    try { res = await fetch(path, { headers: headers(), cache: 'no-store' }); }
    catch (e) { throw new Error('GET ' + path + ': ' + message(e)); }
    if (!res.ok) throw new Error('GET ' + path + ': HTTP ' + res.status + ' ' + (await errorText(res)));
    const blob = await res.blob();
    const opts = { premultiplyAlpha: 'none', colorSpaceConversion: 'none' };
    const size = await sniffSize(blob);
    let bitmap;
    try {
      if (size && size.w > 0 && size.h > 0) {
        const [tw, th] = fit(size.w, size.h, maxSide);
        const o = (tw !== size.w || th !== size.h)
          ? Object.assign({ resizeWidth: tw, resizeHeight: th, resizeQuality: 'high' }, opts) : opts;
        bitmap = await createImageBitmap(blob, o);
      } else {
        const full = await createImageBitmap(blob, opts);
        const [tw, th] = fit(full.width, full.height, maxSide);
        if (tw !== full.width || th !== full.height) {
          bitmap = await createImageBitmap(full, { resizeWidth: tw, resizeHeight: th, resizeQuality: 'high' });
          full.close();
        } else {
          bitmap = full;
        }
      }
    } catch (e) {
      throw new Error('the browser cannot decode ' + path + ' (' + (blob.type || 'unknown type') + ', ' +
                      blob.size + ' bytes): ' + message(e));
    }
    const iw = size ? size.w : bitmap.width, ih = size ? size.h : bitmap.height;
    return { bitmap: bitmap, width: bitmap.width, height: bitmap.height, imageWidth: iw, imageHeight: ih };
  }

  // ---- GrabCut's work image (the SAM tool without a SAM model) -----------------------------------------
  // The last image GrabCut cropped from, decoded at full size as an ImageBitmap (browser memory, never the
  // wasm heap); each run crops its work region from it into an OffscreenCanvas, scaled to sw x sh.
  const gcImage = { path: null, bitmap: null };
  async function grabcutBitmap(path) {
    if (gcImage.path === path && gcImage.bitmap) return gcImage.bitmap;
    let res;
    try { res = await fetch(path, { headers: headers() }); }
    catch (e) { throw new Error('GET ' + path + ': ' + message(e)); }
    if (!res.ok) throw new Error('GET ' + path + ': HTTP ' + res.status + ' ' + (await errorText(res)));
    const blob = await res.blob();
    let bitmap;
    try { bitmap = await createImageBitmap(blob, { premultiplyAlpha: 'none', colorSpaceConversion: 'none' }); }
    catch (e) { throw new Error('the browser cannot decode ' + path + ' for GrabCut: ' + message(e)); }
    if (gcImage.bitmap && gcImage.bitmap.close) gcImage.bitmap.close();
    gcImage.path = path;
    gcImage.bitmap = bitmap;
    return bitmap;
  }
  // -> {rgb: Uint8Array(sw * sh * 3), width: sw, height: sh, millis}
  async function grabcutCrop(path, cx, cy, cw, ch, sw, sh) {
    const t0 = performance.now();
    const bitmap = await grabcutBitmap(path);
    if (cx < 0 || cy < 0 || cx + cw > bitmap.width || cy + ch > bitmap.height)
      throw new Error('GrabCut region ' + cw + 'x' + ch + '+' + cx + '+' + cy + ' is outside ' + path + ' (' +
                      bitmap.width + 'x' + bitmap.height + ')');
    const canvas = new OffscreenCanvas(sw, sh);
    const ctx = canvas.getContext('2d', { willReadFrequently: true });
    ctx.imageSmoothingEnabled = true;
    ctx.imageSmoothingQuality = 'high';
    ctx.drawImage(bitmap, cx, cy, cw, ch, 0, 0, sw, sh);
    const rgba = ctx.getImageData(0, 0, sw, sh).data;
    const rgb = new Uint8Array(sw * sh * 3);
    for (let i = 0, j = 0; i < rgba.length; i += 4, j += 3) {
      rgb[j] = rgba[i]; rgb[j + 1] = rgba[i + 1]; rgb[j + 2] = rgba[i + 2];
    }
    return { rgb: rgb, width: sw, height: sh, millis: performance.now() - t0 };
  }

  // ---- SAM ----------------------------------------------------------------------------------------------
  const sam = {
    version: 1,
    reason: 'checking the server for a SAM model (GET /api/info) ...',
    info: null,
    session: null,         // Promise<ort.InferenceSession>
    embeddings: new Map(), // embedding path -> Promise<{name: ort.Tensor}>, least recently used first
    chain: Promise.resolve(),  // decodes run one at a time (one session)
  };
  function setReason(s) { if (s !== sam.reason) { sam.reason = s; sam.version++; } }

  // The I/O contract table (sam_contract.json, the engine's aff/sam_contract.h), fetched once.
  let contractTable = null;
  function contracts() {
    if (contractTable) return contractTable;
    contractTable = (async () => {
      const res = await fetch(withToken('sam_contract.json'), { headers: headers(), cache: 'no-store' });
      if (!res.ok) throw new Error('GET sam_contract.json: HTTP ' + res.status + ' ' + (await errorText(res)) +
                                   ' (the studio bundle is incomplete: rebuild it with tools/build.sh wasm)');
      const t = await res.json();
      if (!t || t.format !== 'affordance-sam-contract' || t.version !== 1 || !t.contracts)
        throw new Error('sam_contract.json is not version 1 of the affordance-sam-contract format: rebuild the studio');
      return t;
    })();
    contractTable.catch(() => { contractTable = null; });  // retried next time
    return contractTable;
  }
  // The decoder contract of /api/info's sam.contract ("sam" | "sam2"), with the low-res side.
  async function decoderContract() {
    const [t, i] = await Promise.all([contracts(), info]);
    const name = i && i.sam ? i.sam.contract : '';
    const c = t.contracts[name];
    if (!c || !c.decoder) throw new Error('the server\'s SAM contract "' + name + '" is not one of ' +
                                          Object.keys(t.contracts).join(', ') + ' (sam_contract.json)');
    return { decoder: c.decoder, low: t.low_res };
  }
  function portOf(ports, role) { return ports.find((p) => p.role === role) || null; }

  const info = http('GET', '/api/info', null).then((r) => {
    const text = new TextDecoder().decode(r.bytes);
    if (r.status === 0) throw new Error(r.error);
    if (r.status < 200 || r.status >= 300) throw new Error('HTTP ' + r.status + ' ' + text.slice(0, 200));
    const j = JSON.parse(text);
    sam.info = j;
    if (!j.sam) setReason('no SAM model: start affordance review with --sam sam2:ENC,DEC');
    else {
      setReason('');
      // Warm the runtime and the decoder in the background, after the first frames.
      setTimeout(() => { session().catch(() => {}); }, 300);
    }
    return j;
  }).catch((e) => {
    setReason('SAM is unavailable: GET /api/info failed: ' + message(e));
    return null;
  });

  function loadScript(src) {
    return new Promise((resolve, reject) => {
      const s = document.createElement('script');
      s.src = src;
      s.onload = () => resolve();
      s.onerror = () => reject(new Error('could not load ' + src));
      document.head.appendChild(s);
    });
  }

  function session() {
    if (sam.session) return sam.session;
    sam.session = (async () => {
      const i = await info;
      if (!i || !i.sam) throw new Error(sam.reason);
      const decoder = i.sam.decoder || '/api/model/decoder.onnx';
      try {
        if (!window.ort) await loadScript(withToken('ort/ort.wasm.min.js'));
        ort.env.wasm.numThreads = 1;
        ort.env.wasm.proxy = false;
        ort.env.wasm.wasmPaths = { mjs: absolute('ort/ort-wasm-simd-threaded.mjs'),
                                   wasm: absolute('ort/ort-wasm-simd-threaded.wasm') };
        const res = await fetch(decoder, { headers: headers() });
        if (!res.ok) throw new Error('GET ' + decoder + ': HTTP ' + res.status + ' ' + (await errorText(res)));
        const bytes = new Uint8Array(await res.arrayBuffer());
        return await ort.InferenceSession.create(bytes, { executionProviders: ['wasm'] });
      } catch (e) {
        const why = 'the SAM decoder ' + decoder + ' could not be loaded in ONNX Runtime Web: ' + message(e);
        setReason(why);
        throw new Error(why);
      }
    })();
    return sam.session;
  }

  function embedding(path) {
    let p = sam.embeddings.get(path);
    if (p) {  // most recently used goes last
      sam.embeddings.delete(path);
      sam.embeddings.set(path, p);
      return p;
    }
    p = (async () => {
      const res = await fetch(path, { headers: headers() });
      if (!res.ok) throw new Error('GET ' + path + ': HTTP ' + res.status + ' ' + (await errorText(res)));
      const head = res.headers.get('X-Affordance-Embedding');
      if (!head) throw new Error('GET ' + path + ': the answer has no X-Affordance-Embedding header');
      const meta = JSON.parse(head);
      const buf = await res.arrayBuffer();
      const out = {};
      for (const t of meta.tensors || []) {
        const count = t.shape.reduce((a, b) => a * b, 1);
        if (t.offset + count * 4 > buf.byteLength)
          throw new Error('GET ' + path + ': tensor ' + t.name + ' ' + JSON.stringify(t.shape) + ' at byte ' + t.offset +
                          ' runs past the ' + buf.byteLength + ' bytes received');
        const data = (t.offset % 4 === 0) ? new Float32Array(buf, t.offset, count)
                                          : new Float32Array(buf.slice(t.offset, t.offset + count * 4));
        out[t.name] = new ort.Tensor('float32', data, t.shape);
      }
      return out;
    })();
    p.catch(() => sam.embeddings.delete(path));  // a failed fetch is retried next time
    sam.embeddings.set(path, p);
    while (sam.embeddings.size > EMBEDDINGS_KEPT) sam.embeddings.delete(sam.embeddings.keys().next().value);
    return p;
  }

  function inputType(s, name) {
    const md = s.inputMetadata;
    if (!md) return 'float32';
    const m = Array.isArray(md) ? md.find((x) => x && x.name === name) : md[name];
    return (m && m.type) || 'float32';
  }

  async function decodeOnce(req) {
    const s = await session();
    const { decoder, low: LOW } = await decoderContract();
    const emb = await embedding(req.embeddingPath);
    const n = req.pointLabels.length;
    const feeds = {};
    for (const name of s.inputNames) {
      const port = decoder.inputs.find((p) => p.name === name);
      const role = port ? port.role : 'embedding';  // other names are looked up in the embedding
      if (role === 'points') feeds[name] = new ort.Tensor('float32', req.pointCoords, [1, n, 2]);
      else if (role === 'labels') feeds[name] = new ort.Tensor('float32', req.pointLabels, [1, n]);
      else if (role === 'prev_mask')
        feeds[name] = new ort.Tensor('float32', req.maskInput || new Float32Array(LOW * LOW), [1, 1, LOW, LOW]);
      else if (role === 'has_prev_mask')
        feeds[name] = new ort.Tensor('float32', new Float32Array([req.maskInput ? 1 : 0]), [1]);
      else if (role === 'image_size') {
        const type = inputType(s, name);
        const hw = [req.height, req.width];
        feeds[name] = type === 'int64' ? new ort.Tensor('int64', BigInt64Array.from(hw.map(BigInt)), [2])
                    : type === 'int32' ? new ort.Tensor('int32', Int32Array.from(hw), [2])
                    : new ort.Tensor('float32', Float32Array.from(hw), [2]);
      } else if (emb[name]) feeds[name] = emb[name];
      else throw new Error('the decoder wants an input `' + name + '` that the embedding of ' + req.embeddingPath +
                           ' does not have (it has: ' + Object.keys(emb).join(', ') +
                           '): are the encoder and decoder from the same export?');
    }
    const t0 = performance.now();
    const out = await s.run(feeds);
    const millis = performance.now() - t0;
    const lowPort = portOf(decoder.outputs, 'low_res'), scorePort = portOf(decoder.outputs, 'scores');
    const lowOut = lowPort ? out[lowPort.name] : null;
    const low = lowOut && lowOut.dims.length === 4 && lowOut.dims[2] === LOW && lowOut.dims[3] === LOW ? lowOut : null;
    if (!low) throw new Error('the ' + decoder.what + ' has no low-res output (`' + (lowPort ? lowPort.name : '?') + '` ' +
                              (lowPort ? lowPort.dims : '') + '); its outputs: ' + s.outputNames.join(', '));
    const scores = scorePort ? out[scorePort.name] : null;
    if (!scores) throw new Error('the ' + decoder.what + ' has no `' + (scorePort ? scorePort.name : '?') +
                                 '` output; its outputs: ' + s.outputNames.join(', '));
    const c = low.dims[1];
    if (low.data.length !== c * LOW * LOW || scores.data.length < c)
      throw new Error('the decoder answered ' + JSON.stringify(low.dims) + ' logits and ' + scores.data.length +
                      ' scores: expected [1, C, 256, 256] and C scores');
    return { lowRes: low.data, scores: Float32Array.from(scores.data.subarray(0, c)), candidates: c, millis: millis };
  }

  function samDecode(req) {
    const run = sam.chain.then(() => decodeOnce(req)).catch((e) => { throw new Error('SAM decode failed: ' + message(e)); });
    sam.chain = run.catch(() => {});
    return run;
  }

  // ---- tests and benchmarks read these ------------------------------------------------------------------
  window.__studio = window.__studio || {};
  const timing = window.__studioTiming = { script: performance.now(), firstFrame: null };

  window.affBridge = {
    token: token,
    withToken: withToken,
    http: http,
    loadImage: loadImage,
    samDecode: samDecode,
    grabcutCrop: grabcutCrop,
    samReason: () => sam.reason,
    samReasonVersion: () => sam.version,
    embeddingsHeld: () => sam.embeddings.size,
    publish: (key, json) => {
      try { window.__studio[key] = JSON.parse(json); }
      catch (e) { window.__studio[key] = { publish_error: message(e) }; }
    },
    firstFrame: () => { if (timing.firstFrame == null) timing.firstFrame = performance.now(); },
  };
})();
