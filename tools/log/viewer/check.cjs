// The viewer's check (tools/log/check_view.sh), in headless Chromium: opens a page, seeks to
// a time, screenshots it with and without the robot, and writes what the check compares to
// the log (read apart, by hyq-log export): the feet as the page draws them at every STEP-th
// frame, the robot's screen box, the page's timeline and event texts, every console error.
//   node check.cjs --page HTML --at T --out DIR --chromium PATH --profile DIR [--step N]
'use strict';
const fs = require('fs');
const path = require('path');
const { openPage, parseArgs } = require('./browser.cjs');

async function main() {
  const a = parseArgs(process.argv.slice(2), { page: null, at: null, out: null,
    chromium: '/usr/bin/chromium', profile: null, step: '10', size: '960x540' });
  const [width, height] = a.size.split('x').map(Number);
  const { context, page, errors } = await openPage({ chromiumPath: a.chromium,
    profile: a.profile, page: a.page, width, height });
  const res = { errors };
  try {
    if (!errors.length) {
      res.info = await page.evaluate(() => window.hyq.info());
      res.feet = await page.evaluate((step) => window.hyq.feetFrames(0, step), Number(a.step));
      res.seek = await page.evaluate((t) => window.hyq.seek(t), Number(a.at));
      res.box = await page.evaluate(() => window.hyq.robotBox());
      await page.screenshot({ path: path.join(a.out, 'robot.png') });
      await page.evaluate(() => window.hyq.setRobotVisible(false));
      await page.screenshot({ path: path.join(a.out, 'norobot.png') });
      await page.evaluate(() => window.hyq.setRobotVisible(true));
      res.events_text = await page.evaluate(() => document.getElementById('events').innerText);
      res.notice = await page.evaluate(() => {
        const n = document.getElementById('notice');
        return n.style.display === 'none' ? '' : n.innerText;
      });
      res.clock = await page.evaluate(() => document.getElementById('clock').innerText);
      // the controls: play for a while (wall clock), pause; the slider to its middle
      // at 0.1x: a loaded machine may take seconds between the clicks, and at 1x the replay
      // then ran to its end (and the second click played it again from the start)
      await page.selectOption('#speed', '0.1');
      const before = await page.evaluate(() => window.hyq.now());
      await page.click('#play');
      await page.waitForTimeout(1000);
      await page.click('#play');
      const after = await page.evaluate(() => window.hyq.now());
      await page.evaluate(() => {
        const s = document.getElementById('slider');
        s.value = String(Math.floor(Number(s.max) / 2));
        s.dispatchEvent(new Event('input'));
      });
      res.controls = { before, after, slider: await page.evaluate(() => window.hyq.now()) };
    }
  } catch (e) {
    errors.push(`check driver: ${e.message.split('\n')[0]}`);
  } finally {
    await context.close();
  }
  fs.writeFileSync(path.join(a.out, 'page.json'), JSON.stringify(res));
}

main().catch((e) => {
  process.stderr.write(`check.cjs: ${e.message}\n`);
  process.exit(1);
});
