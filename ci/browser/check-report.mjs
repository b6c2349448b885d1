// Loads a vkgate report.html in the system's Chromium, headless and
// offline (every request that is not a file: URL is refused), at the
// 1280x1200 viewport a reader's first screen has, and checks:
//   - the verdict banner says PASSED or FAILED and lies within the first 1200 px;
//   - with --expect-failure, the first failure group's first picture does too;
//   - every <img> loaded (naturalWidth > 0);
//   - no SVG element has a negative width, height or radius;
//   - with --max-bytes N, the file is at most N bytes.
// Prints what it measured as JSON; exits 1 when a check fails, 2 on bad use.
//
//   node ci/browser/check-report.mjs DIR/report.html [--expect-failure]
//        [--max-bytes N] [--screenshot FILE.png]
import { chromium } from 'playwright-core';
import { statSync } from 'node:fs';
import { resolve } from 'node:path';
import { pathToFileURL } from 'node:url';

const args = process.argv.slice(2);
const file = args.find((a) => !a.startsWith('--'));
const opt = (name) => {
  const i = args.indexOf(name);
  return i >= 0 ? args[i + 1] : undefined;
};
if (!file) {
  console.error('usage: check-report.mjs REPORT.html [--expect-failure] [--max-bytes N] [--screenshot PNG]');
  process.exit(2);
}
const expectFailure = args.includes('--expect-failure');
const maxBytes = opt('--max-bytes') ? Number(opt('--max-bytes')) : undefined;
const screenshot = opt('--screenshot');
const VIEWPORT = { width: 1280, height: 1200 };

const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
  args: ['--no-sandbox', '--disable-gpu', '--disable-background-networking'],
});
const problems = [];
let measured;
try {
  const page = await browser.newPage({ viewport: VIEWPORT });
  await page.route('**/*', (route) =>
    route.request().url().startsWith('file:') ? route.continue() : route.abort(),
  );
  await page.goto(pathToFileURL(resolve(file)).href, { waitUntil: 'load' });
  measured = await page.evaluate(() => {
    const box = (el) => (el ? el.getBoundingClientRect() : null);
    const banner = document.querySelector('.banner');
    const firstPicture = document.querySelector('section.group img');
    const negative = [...document.querySelectorAll('svg *')]
      .filter((e) =>
        ['width', 'height', 'r', 'rx', 'ry'].some(
          (a) => e.hasAttribute(a) && parseFloat(e.getAttribute(a)) < 0,
        ),
      )
      .map((e) => e.outerHTML.slice(0, 160));
    return {
      banner: banner ? banner.textContent.trim() : null,
      bannerBottom: banner ? box(banner).bottom + window.scrollY : null,
      firstPictureBottom: firstPicture ? box(firstPicture).bottom + window.scrollY : null,
      images: document.images.length,
      broken: [...document.images]
        .filter((i) => !(i.complete && i.naturalWidth > 0))
        .map((i) => i.getAttribute('src')),
      negative,
      height: document.documentElement.scrollHeight,
    };
  });
  if (screenshot) await page.screenshot({ path: screenshot });
} finally {
  await browser.close();
}
measured.bytes = statSync(file).size;
if (!measured.banner || !/^(PASSED|FAILED)/.test(measured.banner)) {
  problems.push(`no verdict banner (found ${JSON.stringify(measured.banner)})`);
} else if (measured.bannerBottom > VIEWPORT.height) {
  problems.push(`the verdict ends at ${measured.bannerBottom} px, below the first screen`);
}
if (expectFailure) {
  if (measured.firstPictureBottom === null) {
    problems.push('a failing run, but no failure picture in the report');
  } else if (measured.firstPictureBottom > VIEWPORT.height) {
    problems.push(`the first failure picture ends at ${measured.firstPictureBottom} px, below the first screen`);
  }
}
if (measured.broken.length) problems.push(`images that did not load: ${measured.broken.join(', ')}`);
if (measured.negative.length) problems.push(`SVG elements of negative size: ${measured.negative.join(' | ')}`);
if (maxBytes !== undefined && measured.bytes > maxBytes) {
  problems.push(`${measured.bytes} bytes, above the ${maxBytes} allowed`);
}
console.log(JSON.stringify({ file, ...measured, problems }, null, 1));
process.exit(problems.length ? 1 : 0);
