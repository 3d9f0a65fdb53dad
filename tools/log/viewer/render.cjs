// hyq-log video's renderer: opens the replay page in headless Chromium, steps it to each
// frame's time (hyq.seek: no wall clock, so the video is the same every time), takes a
// screenshot and pipes it to ffmpeg (H.264 MP4, yuv420p, or a GIF with its own palette).
//   node render.cjs --page HTML --out FILE.mp4|.gif --fps N --size WxH --chromium PATH
//                   --ffmpeg PATH --profile DIR
'use strict';
const { spawn } = require('child_process');
const { openPage, parseArgs } = require('./browser.cjs');

async function main() {
  const a = parseArgs(process.argv.slice(2), { page: null, out: null, fps: '25',
    size: '1280x720', chromium: '/usr/bin/chromium', ffmpeg: 'ffmpeg', profile: null });
  const fps = Number(a.fps);
  const [width, height] = a.size.split('x').map(Number);
  const gif = a.out.toLowerCase().endsWith('.gif');
  const { context, page, errors } = await openPage({ chromiumPath: a.chromium,
    profile: a.profile, page: a.page, width, height, hash: '#video' });
  try {
    if (errors.length) throw new Error(errors.join('; '));
    const info = await page.evaluate(() => window.hyq.info());
    const n = Math.max(1, Math.round((info.t1 - info.t0) * fps));
    const enc = gif
      ? ['-vf', `split[a][b];[a]palettegen=stats_mode=diff[p];[b][p]paletteuse=dither=bayer`,
        '-loop', '0']
      : ['-c:v', 'libx264', '-pix_fmt', 'yuv420p', '-preset', 'veryfast', '-crf', '24',
        '-movflags', '+faststart'];
    const ff = spawn(a.ffmpeg, ['-hide_banner', '-loglevel', 'error', '-y', '-f', 'image2pipe',
      '-framerate', String(fps), '-c:v', 'mjpeg', '-i', '-', ...enc, '-r', String(fps), a.out],
    { stdio: ['pipe', 'inherit', 'inherit'] });
    const done = new Promise((resolve) => ff.on('close', resolve));
    ff.stdin.on('error', () => {});  // ffmpeg gone: its exit status says why
    const t0 = Date.now();
    for (let i = 0; i < n; i++) {
      await page.evaluate((t) => window.hyq.seek(t), info.t0 + i / fps);
      const jpg = await page.screenshot({ type: 'jpeg', quality: 92 });
      if (!ff.stdin.write(jpg)) await new Promise((r) => ff.stdin.once('drain', r));
      if (errors.length) break;
      if (process.stderr.isTTY && i % 25 === 0) {
        process.stderr.write(`\rhyq-log video: frame ${i + 1}/${n}`);
      }
    }
    ff.stdin.end();
    const rc = await done;
    if (process.stderr.isTTY) process.stderr.write('\r\x1b[K');
    if (errors.length) throw new Error(errors.join('; '));
    if (rc !== 0) throw new Error(`ffmpeg exited with ${rc}`);
    const s = (Date.now() - t0) / 1000;
    process.stderr.write(`hyq-log video: ${n} frames in ${s.toFixed(1)} s ` +
      `(${(n / s).toFixed(1)} frames/s)\n`);
  } finally {
    await context.close();
  }
}

main().catch((e) => {
  process.stderr.write(`hyq-log video: ${e.message}\n`);
  process.exit(1);
});
