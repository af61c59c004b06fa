// Opens HTML pages in headless Chromium, Debian's (CHROMIUM, else /usr/lib/chromium/chromium, the
// binary that /usr/bin/chromium's wrapper script starts), through playwright-core: no browser is
// downloaded. A page fails when it logs a console error, throws, fails to load a resource, or shows
// an image that did not decode (an <img> not complete, or 0 pixels wide), or shows fewer than
// --min-images images. A full-page screenshot of each is kept in --shots DIR as NAME.png, NAME
// the page's absolute path with '/' as '_'. Exit 0 when every page passed, 1 when one failed (or
// did not open), 2 bad usage.
//
//   node check_pages.mjs [--shots DIR] [--min-images N] PAGE.html ...
import { existsSync, mkdirSync } from 'node:fs';
import { join, resolve } from 'node:path';
import { pathToFileURL } from 'node:url';
import { chromium } from 'playwright-core';

function usage(why) {
  console.error(`check_pages: ${why}\nusage: node check_pages.mjs [--shots DIR] [--min-images N] PAGE.html ...`);
  process.exit(2);
}

const pages = [];
let shots = '.';
let minImages = 1;
const args = process.argv.slice(2);
for (let i = 0; i < args.length; ++i) {
  if (args[i] === '--shots') shots = args[++i] ?? usage('--shots needs a directory');
  else if (args[i] === '--min-images') {
    minImages = Number(args[++i]);
    if (!Number.isInteger(minImages) || minImages < 0) usage('--min-images needs a count');
  } else if (args[i].startsWith('--')) usage(`unknown flag ${args[i]}`);
  else pages.push(resolve(args[i]));
}
if (pages.length === 0) usage('no page given');
for (const p of pages) if (!existsSync(p)) usage(`no such page: ${p}`);

const executablePath = process.env.CHROMIUM ?? '/usr/lib/chromium/chromium';
if (!existsSync(executablePath)) usage(`no Chromium at ${executablePath} (bash .ci/setup web installs Debian's; CHROMIUM names another)`);
mkdirSync(shots, { recursive: true });

// --no-sandbox: Chromium's sandbox refuses to run as root, which CI is.
const browser = await chromium.launch({ executablePath, headless: true, args: ['--no-sandbox'] });
let failed = 0;
for (const path of pages) {
  const page = await browser.newPage({ viewport: { width: 1280, height: 900 } });
  const problems = [];
  page.on('console', (m) => { if (m.type() === 'error') problems.push(`console error: ${m.text()}`); });
  page.on('pageerror', (e) => problems.push(`uncaught exception: ${e.message}`));
  page.on('requestfailed', (r) => problems.push(`failed to load ${r.url().slice(0, 120)}: ${r.failure()?.errorText}`));
  const shot = join(shots, `${path.replace(/^\//, '').replaceAll('/', '_').replace(/\.html?$/, '')}.png`);
  let images = [];
  try {
    await page.goto(pathToFileURL(path).href, { waitUntil: 'load' });
    images = await page.$$eval('img', (all) =>
      all.map((i) => ({ src: (i.getAttribute('src') ?? '').slice(0, 60), ok: i.complete && i.naturalWidth > 0 })));
    await page.screenshot({ path: shot, fullPage: true });
  } catch (e) {
    problems.push(`did not open: ${e.message.split('\n')[0]}`);
  }
  for (const i of images) if (!i.ok) problems.push(`broken image: ${i.src}...`);
  if (images.length < minImages) problems.push(`${images.length} images, expected at least ${minImages}`);
  await page.close();
  console.log(`${path}: ${images.length} images, ${problems.length ? 'FAILED' : 'every one shown, no console error'}; screenshot ${shot}`);
  for (const p of problems) console.log(`  ${p}`);
  failed += problems.length > 0;
}
await browser.close();
process.exit(failed ? 1 : 0);
