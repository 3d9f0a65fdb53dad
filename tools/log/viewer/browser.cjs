// Headless Chromium for hyq-log video and the viewer's check: Debian's chromium driven by
// playwright-core (NODE_PATH=build/viewer/node_modules), a fresh profile, no network. The page
// is opened with every console error and uncaught exception collected.
'use strict';
const { chromium } = require('playwright-core');

// What works in a container without a GPU or a display: software WebGL (SwiftShader), no
// sandbox (root), nothing that calls home.
const FLAGS = ['--no-sandbox', '--disable-gpu', '--enable-unsafe-swiftshader',
  '--use-angle=swiftshader', '--disable-quic', '--no-first-run',
  '--disable-background-networking', '--disable-component-update', '--disable-sync',
  '--disable-dev-shm-usage'];

async function openPage({ chromiumPath, profile, page: pagePath, width, height, hash }) {
  const context = await chromium.launchPersistentContext(profile, {
    executablePath: chromiumPath, headless: true, args: FLAGS,
    viewport: { width, height }, deviceScaleFactor: 1, offline: true,
  });
  const errors = [];
  const page = context.pages()[0] || await context.newPage();
  page.on('console', (m) => { if (m.type() === 'error') errors.push(`console: ${m.text()}`); });
  page.on('pageerror', (e) => errors.push(`exception: ${e.message}`));
  page.on('requestfailed', (r) => errors.push(`request failed: ${r.url().slice(0, 120)}`));
  // Only the page itself: anything else it asked for would be the network.
  await page.route('**/*', (route) => {
    const url = route.request().url();
    if (url.startsWith('file://') || url.startsWith('data:') || url.startsWith('blob:')) {
      return route.continue();
    }
    errors.push(`network request refused: ${url.slice(0, 120)}`);
    return route.abort();
  });
  await page.goto('file://' + require('path').resolve(pagePath) + (hash || ''));
  await page.waitForFunction(() => window.hyq && window.hyq.ready, null, { timeout: 30000 })
    .catch((e) => { errors.push(`the page did not get ready: ${e.message.split('\n')[0]}`); });
  return { context, page, errors };
}

function parseArgs(argv, spec) {
  const out = {};
  for (let i = 0; i < argv.length; i += 2) {
    const k = argv[i].replace(/^--/, '');
    if (!(k in spec) || i + 1 >= argv.length) throw new Error(`bad argument ${argv[i]}`);
    out[k] = argv[i + 1];
  }
  for (const k of Object.keys(spec)) {
    if (out[k] === undefined) {
      if (spec[k] === null) throw new Error(`--${k} is missing`);
      out[k] = spec[k];
    }
  }
  return out;
}

module.exports = { openPage, parseArgs, FLAGS };
