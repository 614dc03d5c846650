// library_web_host.js - the glue between web_host.cpp and bridge.js (linked with --js-library). It is the
// only JavaScript that touches the wasm heap or the WebGL context; the work itself (fetch, image decode,
// ONNX Runtime Web) is in bridge.js (window.affBridge). Results go back through the exported
// _aff_web_*_done functions, which only queue them: web_host::poll delivers them on the main loop.
mergeInto(LibraryManager.library, {
  $affGlue__deps: ['malloc'],
  $affGlue: {
    bridge: function () {
      if (!window.affBridge) throw new Error('bridge.js is not loaded (index.html must load it before studio.js)');
      return window.affBridge;
    },
    // A malloc'ed NUL-terminated UTF-8 copy of `s` (0 for ""); web_host.cpp frees it.
    str: function (s) {
      if (!s) return 0;
      var bytes = new TextEncoder().encode(String(s));
      var p = _malloc(bytes.length + 1);
      HEAPU8.set(bytes, p);
      HEAPU8[p + bytes.length] = 0;
      return p;
    },
    bytes: function (u8) {
      var p = _malloc(Math.max(1, u8.length));
      HEAPU8.set(u8, p);
      return p;
    },
    floats: function (f32) {
      var p = _malloc(Math.max(4, f32.length * 4));
      HEAPF32.set(f32, p >> 2);
      return p;
    },
    message: function (e) { return (e && e.message) ? e.message : String(e); },
  },

  aff_js_http__deps: ['$affGlue'],
  aff_js_http: function (req, method, pathPtr, bodyPtr, bodyLen) {
    var path = UTF8ToString(pathPtr);
    var body = method === 1 ? UTF8ToString(bodyPtr, bodyLen) : null;
    affGlue.bridge().http(method === 1 ? 'POST' : 'GET', path, body).then(function (r) {
      var u8 = r.bytes || new TextEncoder().encode(r.body || '');
      _aff_web_http_done(req, r.status | 0, affGlue.bytes(u8), u8.length, affGlue.str(r.error || ''));
    }, function (e) {
      _aff_web_http_done(req, 0, 0, 0, affGlue.str('fetch ' + path + ': ' + affGlue.message(e)));
    });
  },

  aff_js_load_texture__deps: ['$affGlue', '$GL'],
  aff_js_load_texture: function (req, pathPtr, maxSide) {
    var path = UTF8ToString(pathPtr);
    var limit = Math.min(maxSide, GLctx.getParameter(GLctx.MAX_TEXTURE_SIZE) || maxSide);
    affGlue.bridge().loadImage(path, limit).then(function (im) {
      // A texture made here, registered in emscripten's GL name table so that C++ (ImGui's ImTextureID,
      // glDeleteTextures) sees it like one from glGenTextures.
      var gl = GLctx;
      var tex = gl.createTexture();
      var id = GL.getNewId(GL.textures);
      tex.name = id;
      GL.textures[id] = tex;
      var prev = gl.getParameter(gl.TEXTURE_BINDING_2D);
      var prevUnpack = gl.getParameter(gl.PIXEL_UNPACK_BUFFER_BINDING);
      gl.bindBuffer(gl.PIXEL_UNPACK_BUFFER, null);
      gl.bindTexture(gl.TEXTURE_2D, tex);
      gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MIN_FILTER, gl.LINEAR);
      gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MAG_FILTER, gl.LINEAR);
      gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_S, gl.CLAMP_TO_EDGE);
      gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_T, gl.CLAMP_TO_EDGE);
      gl.pixelStorei(gl.UNPACK_FLIP_Y_WEBGL, false);
      gl.pixelStorei(gl.UNPACK_PREMULTIPLY_ALPHA_WEBGL, false);
      gl.pixelStorei(gl.UNPACK_ROW_LENGTH, 0);
      gl.pixelStorei(gl.UNPACK_SKIP_ROWS, 0);
      gl.pixelStorei(gl.UNPACK_SKIP_PIXELS, 0);
      gl.texImage2D(gl.TEXTURE_2D, 0, gl.RGBA, gl.RGBA, gl.UNSIGNED_BYTE, im.bitmap);
      var glErr = gl.getError();
      gl.bindTexture(gl.TEXTURE_2D, prev);
      gl.bindBuffer(gl.PIXEL_UNPACK_BUFFER, prevUnpack);
      if (im.bitmap.close) im.bitmap.close();
      if (glErr !== 0) {
        gl.deleteTexture(tex);
        GL.textures[id] = null;
        _aff_web_texture_done(req, 0, 0, 0, im.imageWidth, im.imageHeight,
                              affGlue.str('uploading ' + path + ' (' + im.width + 'x' + im.height + ') failed: WebGL error ' + glErr));
        return;
      }
      _aff_web_texture_done(req, id, im.width, im.height, im.imageWidth, im.imageHeight, 0);
    }, function (e) {
      _aff_web_texture_done(req, 0, 0, 0, 0, 0, affGlue.str(affGlue.message(e)));
    });
  },

  aff_js_sam_decode__deps: ['$affGlue'],
  aff_js_sam_decode: function (req, embPtr, coordsPtr, labelsPtr, n, maskPtr, width, height) {
    var request = {
      embeddingPath: UTF8ToString(embPtr),
      pointCoords: HEAPF32.slice(coordsPtr >> 2, (coordsPtr >> 2) + n * 2),
      pointLabels: HEAPF32.slice(labelsPtr >> 2, (labelsPtr >> 2) + n),
      maskInput: maskPtr ? HEAPF32.slice(maskPtr >> 2, (maskPtr >> 2) + 256 * 256) : null,
      width: width, height: height,
    };
    affGlue.bridge().samDecode(request).then(function (r) {
      _aff_web_sam_done(req, affGlue.floats(r.lowRes), r.candidates, affGlue.floats(r.scores), r.millis, 0);
    }, function (e) {
      _aff_web_sam_done(req, 0, 0, 0, 0, affGlue.str(affGlue.message(e)));
    });
  },

  // GrabCut's work image: bridge.js crops and scales the region from the image's ImageBitmap; only these
  // sw x sh RGB bytes enter the wasm heap (web_host.cpp runs cv::grabCut on them).
  aff_js_grabcut_crop__deps: ['$affGlue'],
  aff_js_grabcut_crop: function (req, pathPtr, cx, cy, cw, ch, sw, sh) {
    var path = UTF8ToString(pathPtr);
    affGlue.bridge().grabcutCrop(path, cx, cy, cw, ch, sw, sh).then(function (r) {
      _aff_web_grabcut_pixels(req, affGlue.bytes(r.rgb), r.width, r.height, r.millis, 0);
    }, function (e) {
      _aff_web_grabcut_pixels(req, 0, 0, 0, 0, affGlue.str(affGlue.message(e)));
    });
  },

  aff_js_sam_reason_version__deps: ['$affGlue'],
  aff_js_sam_reason_version: function () { return affGlue.bridge().samReasonVersion(); },

  aff_js_sam_reason__deps: ['$affGlue'],
  aff_js_sam_reason: function (buf, capacity) {
    var s = affGlue.bridge().samReason();
    stringToUTF8(s, buf, capacity);
    return lengthBytesUTF8(s) < capacity ? lengthBytesUTF8(s) : capacity - 1;
  },

  aff_js_publish__deps: ['$affGlue'],
  aff_js_publish: function (keyPtr, jsonPtr) {
    window.__studioWasmBytes = HEAP8.length;  // the wasm memory's size, for the benchmark
    affGlue.bridge().publish(UTF8ToString(keyPtr), UTF8ToString(jsonPtr));
  },

  // The canvas's CSS size and the device pixel ratio; main.cpp keeps the drawing buffer at css * dpr.
  aff_js_canvas_metrics: function (out) {
    var c = Module['canvas'];
    var r = c.getBoundingClientRect();
    HEAPF64[(out >> 3) + 0] = r.width;
    HEAPF64[(out >> 3) + 1] = r.height;
    HEAPF64[(out >> 3) + 2] = window.devicePixelRatio || 1;
    HEAPF64[(out >> 3) + 3] = c.width;
    HEAPF64[(out >> 3) + 4] = c.height;
  },
  aff_js_canvas_resize: function (w, h) {
    var c = Module['canvas'];
    if (c.width !== w) c.width = w;
    if (c.height !== h) c.height = h;
  },
  // Called at the end of every frame: counts frames (window.__studioFrame) and runs a one-shot hook
  // (window.__studioAfterFrame) that tests use to release a key after exactly one frame has seen it.
  aff_js_frame_done__deps: ['$affGlue'],
  aff_js_frame_done: function (n, workMs) {
    if (n === 1) affGlue.bridge().firstFrame();
    window.__studioFrame = n;
    window.__studioFrameWork = workMs;  // ms spent in this frame's callback (the app + issuing GL calls)
    var hook = window.__studioAfterFrame;
    if (hook) { window.__studioAfterFrame = null; hook(n); }
  },
});
