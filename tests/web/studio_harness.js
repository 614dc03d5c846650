// studio_harness.js - what the studio's browser test (tests/web/test_studio.js) and benchmark
// (bench/bench_studio.js) share: starting `affordance review` as a real process, Debian's Chromium
// through playwright-core with a fresh profile, and reading the studio's published state
// (window.__studio.state, shared/studio/app.h state_json).
'use strict';
const { spawn, spawnSync } = require('child_process');
const fs = require('fs');
const os = require('os');
const path = require('path');

// ref: docs/reference/toolchain.md "Browser tests": Debian's Chromium, headless, a fresh profile.
const CHROMIUM_ARGS = ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
  '--disable-background-networking', '--disable-component-update', '--disable-sync',
  '--enable-precise-memory-info'];

function parseArgs(argv, defaults) {
  const out = Object.assign({}, defaults);
  for (let i = 0; i < argv.length; i++) {
    const a = argv[i];
    if (!a.startsWith('--')) throw new Error('unexpected argument ' + a);
    const key = a.slice(2).replace(/-/g, '_');
    if (i + 1 >= argv.length || argv[i + 1].startsWith('--')) out[key] = true;
    else out[key] = argv[++i];
  }
  return out;
}

function requirePlaywright(nodeModules) {
  const candidates = [];
  if (nodeModules) candidates.push(path.resolve(nodeModules, 'playwright-core'));
  candidates.push('playwright-core');
  for (const c of candidates) {
    try { return require(c); } catch (e) { /* next */ }
  }
  throw new Error('playwright-core not found (looked in ' + candidates.join(', ') + '): run tools/setup.sh');
}

function mkTemp(prefix) { return fs.mkdtempSync(path.join(os.tmpdir(), prefix)); }

// Runs a command to completion; throws with its stderr when it fails.
function run(cmd, args, opts) {
  const r = spawnSync(cmd, args, Object.assign({ encoding: 'utf8', maxBuffer: 1 << 28 }, opts || {}));
  if (r.error) throw new Error(cmd + ': ' + r.error.message);
  if (r.status !== 0)
    throw new Error(path.basename(cmd) + ' ' + args.join(' ') + ' exited ' + r.status + ':\n' + (r.stderr || '') + (r.stdout || ''));
  return r.stdout;
}

// Starts `affordance review ...` and resolves with {proc, url, origin, log()} once it printed its URL.
function startServer(affordance, args, timeoutMs) {
  return new Promise((resolve, reject) => {
    const proc = spawn(affordance, ['review'].concat(args), { stdio: ['ignore', 'pipe', 'pipe'] });
    let out = '', err = '', done = false;
    const timer = setTimeout(() => {
      if (done) return;
      done = true;
      proc.kill('SIGKILL');
      reject(new Error('affordance review printed no URL within ' + timeoutMs + ' ms\nstdout: ' + out + '\nstderr: ' + err));
    }, timeoutMs || 30000);
    proc.stdout.on('data', (d) => {
      out += d;
      const m = out.match(/affordance review: (http:\/\/[^\s]+)/);
      if (m && !done) {
        done = true;
        clearTimeout(timer);
        const url = m[1];
        resolve({ proc: proc, url: url, origin: new URL(url).origin, port: +new URL(url).port, log: () => err });
      }
    });
    proc.stderr.on('data', (d) => { err += d; });
    proc.on('exit', (code, sig) => {
      if (done) return;
      done = true;
      clearTimeout(timer);
      reject(new Error('affordance review exited (' + (code != null ? 'code ' + code : sig) + ') before printing a URL:\n' + err));
    });
  });
}

function stopServer(s, signal) {
  return new Promise((resolve) => {
    if (!s || !s.proc || s.proc.exitCode !== null || s.proc.signalCode !== null) return resolve();
    s.proc.once('exit', () => resolve());
    s.proc.kill(signal || 'SIGTERM');
  });
}

async function api(origin, method, p, body) {
  const res = await fetch(origin + p, {
    method: method,
    headers: body !== undefined ? { 'Content-Type': 'application/json' } : {},
    body: body !== undefined ? JSON.stringify(body) : undefined,
  });
  const text = await res.text();
  let json = null;
  try { json = JSON.parse(text); } catch (e) { /* not JSON */ }
  if (!res.ok) throw new Error(method + ' ' + p + ': HTTP ' + res.status + ' ' + text.slice(0, 400));
  return json;
}

async function launchBrowser(pw, chromium, viewport, deviceScaleFactor) {
  const profile = mkTemp('aff-chromium-');
  const context = await pw.chromium.launchPersistentContext(profile, {
    executablePath: chromium,
    headless: true,
    args: CHROMIUM_ARGS,
    viewport: viewport || { width: 1400, height: 860 },
    deviceScaleFactor: deviceScaleFactor || 1,
  });
  const page = context.pages()[0] || await context.newPage();
  const logs = [];
  page.on('console', (m) => logs.push(m.type() + ': ' + m.text()));
  page.on('pageerror', (e) => logs.push('pageerror: ' + e.message));
  return {
    context: context, page: page, logs: logs,
    close: async () => { await context.close(); fs.rmSync(profile, { recursive: true, force: true }); },
  };
}

function state(page) { return page.evaluate(() => (window.__studio && window.__studio.state) || null); }

// Waits until pred(state) is true; the error names what was waited for and shows the last state.
async function waitState(page, what, pred, timeoutMs) {
  const t0 = Date.now();
  let last = null;
  for (;;) {
    last = await state(page);
    try { if (last && pred(last)) return last; } catch (e) { /* not there yet */ }
    if (Date.now() - t0 > (timeoutMs || 10000))
      throw new Error('timed out after ' + (timeoutMs || 10000) + ' ms waiting for ' + what + '; last state: ' +
                      JSON.stringify(last).slice(0, 1500));
    await page.waitForTimeout(25);
  }
}

// Waits for n more frames to be drawn (window.__studioFrame, counted by web/studio/main.cpp).
async function frames(page, n) {
  await page.waitForFunction((target) => (window.__studioFrame || 0) >= target,
                             (await page.evaluate(() => window.__studioFrame || 0)) + n, { timeout: 15000, polling: 'raf' });
}

// DOM keyCodes as emscripten's GLFW reads them (event.keyCode).
function keyCode(name) {
  const named = { Enter: 13, Escape: 27, Control: 17, Shift: 16, Alt: 18, Tab: 9, Backspace: 8, Delete: 46,
                  ArrowLeft: 37, ArrowUp: 38, ArrowRight: 39, ArrowDown: 40, Home: 36, End: 35, '/': 191,
                  '+': 187, '=': 187, '-': 189, ' ': 32 };
  if (named[name] !== undefined) return named[name];
  if (/^[a-zA-Z0-9]$/.test(name)) return name.toUpperCase().charCodeAt(0);
  throw new Error('no keyCode for key ' + JSON.stringify(name));
}

// Presses a key (with modifiers) for exactly ONE frame: keydown now, keyup from the hook the studio runs
// at the end of the next frame (window.__studioAfterFrame). ImGui 1.86 reads key state once per frame and
// repeats a held key after 0.25 s, so on a slow software-rendered frame a key held "a little" would
// repeat or be missed; this makes a press one press. Resolves after that frame.
async function press(page, name, modifiers) {
  const codes = (modifiers || []).map(keyCode).concat([keyCode(name)]);
  await page.evaluate((codes) => new Promise((resolve) => {
    const fire = (type, code) => {
      const e = new KeyboardEvent(type, { bubbles: true, cancelable: true });
      Object.defineProperty(e, 'keyCode', { get: () => code });
      Object.defineProperty(e, 'which', { get: () => code });
      window.dispatchEvent(e);
    };
    for (const c of codes) fire('keydown', c);
    window.__studioAfterFrame = () => {
      for (const c of codes.slice().reverse()) fire('keyup', c);
      resolve();
    };
  }), codes);
}

module.exports = { CHROMIUM_ARGS, parseArgs, requirePlaywright, mkTemp, run, startServer, stopServer, api,
  launchBrowser, state, waitState, frames, press, keyCode };
