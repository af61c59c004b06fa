// Renders jobs in a browser renderer inside Debian's Chromium (CHROMIUM, else
// /usr/lib/chromium/chromium), driven by playwright-core: no browser is downloaded. The page and
// the packages of package-lock.json are served on 127.0.0.1 (an ephemeral port) by this script, so
// ES modules load as they would from any web server; a job's files are served under /job/N/.
//
//   node render_page.mjs --renderer vtkjs|niivue [--seed S] JOB.json OUT.raw
//   node render_page.mjs --serve FILE [--idle SECONDS]
//
// JOB.json is what the Python adapter (studies/adapters/vtkjs_render.py) derived from the scene:
// the renderer's own parameters, and `volume`, a float32 file beside JOB.json. The renderer's
// module (RENDERER.mjs here) exports render(job), which renders job.timed + 1 times and returns
// { width, height, rgba: base64 float32 RGBA (row 0 at the bottom, as GL reads it), ...what it
// reports }, and leaves nothing behind (its WebGL context released). Before each job Math.random
// is reseeded with --seed (vtk.js draws its jitter texture from it).
//
// --serve keeps one Chromium and this server running for successive renders (a battery renders a
// hundred images; starting Chromium and loading vtk.js's 140 modules is most of a render that
// starts afresh): it writes {"url", "pid", "token"} to FILE (mode 0600), renders what clients post
// to /render with that token ({renderer, seed, job, out}: the paths of JOB.json and OUT.raw; the
// reply {ok, report} or {ok: false, error}), and exits after --idle seconds (default 120) without
// one, or on SIGTERM, removing FILE. The adapters post to it themselves (studies/adapters/web.py).
// The renderer's page and modules stay loaded between jobs; the render itself is measured inside
// the page, never the load.
//
// A client prints the module's report as one JSON line and writes OUT.raw (float32 RGBA as read
// back, rows bottom first); exit 0, 3 when the page failed (an exception, a console error, a
// failed request), 2 bad usage.
import { randomBytes } from 'node:crypto';
import { createServer } from 'node:http';
import { existsSync, readFileSync, renameSync, rmSync, statSync, writeFileSync } from 'node:fs';
import { basename, dirname, extname, join, normalize, resolve, sep } from 'node:path';
import { fileURLToPath } from 'node:url';

const here = dirname(fileURLToPath(import.meta.url));
const renderers = ['vtkjs', 'niivue'];
function usage(why) {
  console.error(`render_page: ${why}\nusage: node render_page.mjs --renderer vtkjs|niivue [--seed S] JOB.json OUT.raw\n` +
                '       node render_page.mjs --serve FILE [--idle SECONDS]');
  process.exit(2);
}
const opt = { renderer: null, seed: 1, serve: null, idle: 120, files: [] };
const args = process.argv.slice(2);
for (let i = 0; i < args.length; ++i) {
  const flag = args[i], value = () => args[++i] ?? usage(`${flag} needs a value`);
  if (flag === '--renderer') opt.renderer = value();
  else if (flag === '--seed') opt.seed = Number(value());
  else if (flag === '--serve') opt.serve = value();
  else if (flag === '--idle') opt.idle = Number(value());
  else if (flag.startsWith('--')) usage(`unknown flag ${flag}`);
  else opt.files.push(resolve(flag));
}

// vtk.js imports three CommonJS packages by name; the browser loads ES modules only, so those are
// served wrapped: module.exports becomes the default export (none of them needs require at load).
const commonjs = { 'fast-deep-equal': 'fast-deep-equal/index.js', seedrandom: 'seedrandom/seedrandom.js',
                   'spark-md5': 'spark-md5/spark-md5.js' };
const imports = { 'gl-matrix': '/node_modules/gl-matrix/esm/index.js', '@kitware/vtk.js/': '/node_modules/@kitware/vtk.js/' };
for (const name of Object.keys(commonjs)) imports[name] = `/cjs/${name}.js`;
const page_html = `<!doctype html><html><head><meta charset="utf-8">
<script type="importmap">${JSON.stringify({ imports })}</script></head>
<body style="margin:0;background:#000"><div id="view"></div></body></html>`;

const types = { '.js': 'text/javascript', '.mjs': 'text/javascript', '.json': 'application/json', '.html': 'text/html' };
function inside(root, path) {
  const p = normalize(join(root, path));
  return p === root || p.startsWith(root + sep) ? p : null;
}

// The server: static files (the packages cacheable: they do not change while it runs), the jobs'
// files, and, when serving, POST /render.
async function startServer(jobs, onRender, token = null) {
  const server = createServer(async (req, res) => {
    let url;
    try {
      url = decodeURIComponent(new URL(req.url, 'http://x').pathname);
    } catch {
      res.writeHead(400); res.end(); return;
    }
    if (req.method === 'POST' && url === '/render' && onRender) {
      // Only a client that read the server's file (mode 0600) may post: a job names a file to write.
      if (req.headers['x-vrquad-token'] !== token) { res.writeHead(403); res.end(); return; }
      let request;
      try {
        let text = '';
        for await (const chunk of req) text += chunk;
        request = JSON.parse(text);
      } catch {
        res.writeHead(400); res.end(); return;
      }
      const reply = await onRender(request);
      res.writeHead(200, { 'Content-Type': 'application/json' });
      res.end(JSON.stringify(reply));
      return;
    }
    let body = null, type = 'application/octet-stream', cache = 'max-age=3600';
    if (url === '/') body = page_html, type = 'text/html', cache = 'no-store';
    else if (url === '/favicon.ico') body = '', type = 'image/x-icon';
    else if (url.startsWith('/cjs/') && commonjs[url.slice(5, -3)]) {
      const src = readFileSync(join(here, 'node_modules', commonjs[url.slice(5, -3)]), 'utf8');
      body = `const module = { exports: {} }; const exports = module.exports;
const require = (n) => { throw new Error('no require(' + n + ') in the browser'); };
${src}
export default module.exports;`;
      type = 'text/javascript';
    } else {
      const m = url.match(/^\/job\/(\d+)\/(.*)$/);
      const file = m ? (jobs.has(m[1]) ? inside(jobs.get(m[1]), m[2]) : null) : inside(here, url.slice(1));
      if (m || !url.startsWith('/node_modules/')) cache = 'no-store';  // the packages are cached, this checkout's pages not
      if (file && existsSync(file) && statSync(file).isFile()) body = readFileSync(file), type = types[extname(file)] ?? type;
    }
    if (body === null) { res.writeHead(404); res.end(); return; }
    res.writeHead(200, { 'Content-Type': type, 'Cache-Control': cache });
    res.end(body);
  });
  await new Promise((ok) => server.listen(0, '127.0.0.1', ok));
  return { server, origin: `http://127.0.0.1:${server.address().port}` };
}

async function launch() {
  const { chromium } = await import('playwright-core');
  const executablePath = process.env.CHROMIUM ?? '/usr/lib/chromium/chromium';
  if (!existsSync(executablePath)) throw new Error(`no Chromium at ${executablePath} (bash .ci/setup web installs Debian's)`);
  // --no-sandbox: Chromium's sandbox refuses to run as root, which CI is. WebGL2 runs on
  // SwiftShader (Chromium's CPU rasterizer) where no GPU is present.
  const browser = await chromium.launch({ executablePath, headless: true, args: ['--no-sandbox', '--enable-unsafe-swiftshader'] });
  return { browser, context: await browser.newContext() };
}

// The pages a renderer's jobs run in, loaded once and reused (their modules' load is 0.4 s of a
// job), one per job in flight: certify renders two tests at once, and each page has its own
// Math.random and WebGL state. Math.random is a generator (mulberry32) whose seed vrquadSeed(s)
// sets, installed before any script runs; a page's console errors, uncaught exceptions and failed
// requests are its current job's problems.
const idle = new Map();  // renderer -> pages loaded and free
async function takePage(context, origin, renderer) {
  const free = idle.get(renderer) ?? [];
  if (free.length) return free.pop();
  const page = await context.newPage();
  try {
    return await loadPage(page, origin, renderer);
  } catch (e) {
    await page.close().catch(() => {});
    throw e;
  }
}
async function loadPage(page, origin, renderer) {
  const entry = { page, renderer, problems: [] };
  page.on('console', (m) => { if (m.type() === 'error') entry.problems.push(`console error: ${m.text()}`); });
  page.on('pageerror', (e) => entry.problems.push(`uncaught exception: ${e.message}`));
  page.on('response', (r) => { if (r.status() >= 400) entry.problems.push(`${r.status()} for ${r.url()}`); });
  await page.addInitScript(() => {
    let a = 0;
    window.vrquadSeed = (s) => { a = (s * 2654435761 + 1) >>> 0; };
    Math.random = () => {
      a = (a + 0x6d2b79f5) >>> 0;
      let t = a;
      t = Math.imul(t ^ (t >>> 15), t | 1);
      t ^= t + Math.imul(t ^ (t >>> 7), t | 61);
      return ((t ^ (t >>> 14)) >>> 0) / 4294967296;
    };
  });
  await page.goto(`${origin}/`, { waitUntil: 'load' });
  return entry;
}
function releasePage(entry) {
  if (!idle.has(entry.renderer)) idle.set(entry.renderer, []);
  idle.get(entry.renderer).push(entry);
}

// One job; { ok, report } or { ok: false, error }. A page whose job failed is closed, not reused.
let job_count = 0;
const job_timeout = 300;
async function renderJob(context, origin, jobs, { renderer, seed, job: jobPath, out: outPath }) {
  const id = String(++job_count);
  jobs.set(id, dirname(jobPath));
  let entry = null;
  try {
    const job = JSON.parse(readFileSync(jobPath, 'utf8'));
    entry = await takePage(context, origin, renderer);
    entry.problems = [];
    await entry.page.setViewportSize({ width: Math.max(job.width, 64), height: Math.max(job.height, 64) });
    // The job (a megabyte of table nodes) is fetched by the page: handing it to evaluate costs 0.5 s.
    // A render that hangs fails the job after job_timeout seconds rather than holding the server.
    let timer;
    const timeout = new Promise((_, fail) => { timer = setTimeout(() => fail(new Error(`no image after ${job_timeout} s`)), job_timeout * 1000); });
    const result = await Promise.race([timeout, entry.page.evaluate(async ({ module, file, seed }) => {
      const job = await (await fetch(file)).json();
      job.volume = file.replace(/[^/]*$/, job.volume);
      const m = await import(module);  // before seeding: loading a module may draw from Math.random
      window.vrquadSeed(seed);
      return m.render(job);
    }, { module: `/${renderer}.mjs`, file: `/job/${id}/${basename(jobPath)}`, seed })]).finally(() => clearTimeout(timer));
    if (entry.problems.length) throw new Error(entry.problems.join('; '));
    const rgba = Buffer.from(result.rgba, 'base64');
    if (rgba.length !== 16 * job.width * job.height) throw new Error(`read back ${rgba.length} bytes, not ${16 * job.width * job.height}`);
    writeFileSync(`${outPath}.tmp`, rgba);
    renameSync(`${outPath}.tmp`, outPath);
    delete result.rgba;
    releasePage(entry);
    return { ok: true, report: { ...result, browser: context.browser().version() } };
  } catch (e) {
    if (entry) await entry.page.close().catch(() => {});
    return { ok: false, error: `${renderer} failed in the page: ${e.message.split('\n')[0]}` };
  } finally {
    jobs.delete(id);
  }
}

if (opt.serve) {
  if (!Number.isFinite(opt.idle) || opt.idle <= 0) usage('--idle needs seconds > 0');
  const { browser, context } = await launch();
  let last = Date.now(), busy = 0;
  const jobs = new Map();
  const token = randomBytes(16).toString('hex');
  const { server, origin } = await startServer(jobs, async (request) => {
    ++busy;
    try { return await renderJob(context, origin, jobs, request); } finally { --busy; last = Date.now(); }
  }, token);
  writeFileSync(`${opt.serve}.tmp`, JSON.stringify({ url: origin, pid: process.pid, token }), { mode: 0o600 });
  renameSync(`${opt.serve}.tmp`, opt.serve);
  const stop = () => { rmSync(opt.serve, { force: true }); process.exit(0); };  // Chromium goes with its parent's pipe
  process.on('SIGTERM', stop);
  process.on('SIGINT', stop);
  browser.on('disconnected', stop);  // a crashed Chromium: the next client starts a server afresh
  setInterval(() => { if (!busy && Date.now() - last > opt.idle * 1000) stop(); }, 1000);
} else {
  if (!renderers.includes(opt.renderer)) usage('--renderer must be vtkjs or niivue');
  if (!Number.isInteger(opt.seed) || opt.seed < 0) usage('--seed needs an integer >= 0');
  if (opt.files.length !== 2) usage('JOB.json and OUT.raw expected');
  const [job, out] = opt.files;
  if (!existsSync(job)) usage(`no such job: ${job}`);
  const request = { renderer: opt.renderer, seed: opt.seed, job, out };
  let reply = null, launched = null;
  try {
    launched = await launch();
    const jobs = new Map();
    const { server, origin } = await startServer(jobs, null);
    reply = await renderJob(launched.context, origin, jobs, request);
    server.close();
  } catch (e) {
    reply = { ok: false, error: e.message.split('\n')[0] };
  }
  if (launched) await launched.browser.close();
  if (reply.ok) console.log(JSON.stringify(reply.report));
  else console.error(`render_page: ${reply.error}`);
  process.exit(reply.ok ? 0 : 3);
}
