// Drives a replay page in headless Chromium (puppeteer-core) for tests/viewer/replay_browser_test.cpp:
//   node browser.cjs URL REQUEST.json RESULT.json
// REQUEST: {times: [s...], probe_links: [link names], screenshots: [{t, file}]}. RESULT: every console
// error, page error and failed request; per time and run the sample shown, the link frames, the
// obstacle positions, and for each probe link whether the pixel its origin projects to changes when
// the robot is hidden; a coarse pixel grid per time (to tell frames apart).
const fs = require('fs');
const puppeteer = require('puppeteer-core');

async function main() {
  const [url, requestFile, resultFile] = process.argv.slice(2);
  const request = JSON.parse(fs.readFileSync(requestFile, 'utf8'));
  const browser = await puppeteer.launch({
    executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
    headless: true,
    args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--window-size=1280,800'],
    defaultViewport: { width: 1280, height: 800 },
  });
  const result = { console_errors: [], page_errors: [], failed_requests: [], runs: [], times: [] };
  try {
    const page = await browser.newPage();
    page.on('console', (m) => {
      if (m.type() === 'error') result.console_errors.push(m.text());
    });
    page.on('pageerror', (e) => result.page_errors.push(String(e.message || e)));
    page.on('requestfailed', (r) => result.failed_requests.push(`${r.url().slice(0, 200)}: ${r.failure().errorText}`));
    page.on('response', (r) => {
      if (r.status() >= 400) result.failed_requests.push(`${r.url().slice(0, 200)}: HTTP ${r.status()}`);
    });
    await page.goto(url, { waitUntil: 'load', timeout: 120000 });
    await page.waitForFunction('window.nullspaceReplay && (window.nullspaceReplay.ready || window.nullspaceReplay.error)', {
      timeout: 120000,
    });
    result.error = await page.evaluate(() => window.nullspaceReplay.error);
    result.notices = await page.evaluate(() => [...document.querySelectorAll('.ns-notice div')].map((d) => d.textContent));
    if (!result.error) {
      result.runs = await page.evaluate(() => window.nullspaceReplay.runs);
      result.duration = await page.evaluate(() => window.nullspaceReplay.duration);
      for (const t of request.times) {
        const entry = await page.evaluate(
          (time, probes) => {
            const api = window.nullspaceReplay;
            const indices = api.seek(time);
            const runs = indices.map((index, run) => {
              const frames = api.linkFrames(run);
              const probed = probes
                .filter((name) => name in frames)
                .map((name) => {
                  const m = frames[name];
                  const [x, y] = api.project(run, [m[12], m[13], m[14]]);
                  const shown = api.pixel(x, y);
                  api.setRobotVisible(false);
                  const hidden = api.pixel(x, y);
                  api.setRobotVisible(true);
                  return { link: name, x, y, shown, hidden };
                });
              return { index, frames, obstacles: api.obstaclePositions(run), probes: probed };
            });
            return { t: time, runs, grid: api.grid(32, 24) };
          },
          t,
          request.probe_links || [],
        );
        result.times.push(entry);
      }
      for (const shot of request.screenshots || []) {
        await page.evaluate((time) => window.nullspaceReplay.seek(time), shot.t);
        await page.screenshot({ path: shot.file });
      }
    }
  } finally {
    await browser.close();
  }
  fs.writeFileSync(resultFile, JSON.stringify(result));
}

main().catch((e) => {
  console.error(`browser.cjs: ${e.stack || e}`);
  process.exit(1);
});
