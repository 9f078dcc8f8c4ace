// Browser check of the reproduce report (run by .ci/browser): loads index.html in headless
// Chromium, fails on any console error or page error, on an interactive plot that did not
// render (no data-rendered mark, or a blank canvas), or on a hover that does not update the
// readout; writes screenshots of the first screen and of Case A's overlay.
//
// usage: node check.mjs REPORT_DIR SHOT_DIR   (NODE_PATH must reach playwright-core)
import { createRequire } from "module";
const require = createRequire(process.cwd() + "/");
const { chromium } = require("playwright-core");

const [report, shots] = process.argv.slice(2);
const exe = process.env.CHROMIUM || "/usr/bin/chromium";
const browser = await chromium.launch({ executablePath: exe, args: ["--no-sandbox"] });
const page = await browser.newPage({ viewport: { width: 1400, height: 1000 } });
const problems = [];
page.on("console", (m) => { if (m.type() === "error") problems.push("console: " + m.text()); });
page.on("pageerror", (e) => problems.push("page error: " + e.message));
page.on("requestfailed", (r) => problems.push("request failed: " + r.url()));
await page.goto("file://" + report + "/index.html", { waitUntil: "load" });
await page.waitForTimeout(500);

const canvases = await page.$$eval("div.iplot canvas", (cs) => cs.map((c) => {
  const ctx = c.getContext("2d");
  const d = ctx.getImageData(0, 0, c.width, c.height).data;
  let ink = 0;
  for (let i = 0; i < d.length; i += 4 * 7) if (d[i] < 200 || d[i + 1] < 200 || d[i + 2] < 200) ink++;
  return { kind: c.dataset.kind, rendered: c.dataset.rendered === "1", ink, w: c.width };
}));
if (canvases.length === 0) problems.push("no interactive plots in the page");
canvases.forEach((c, k) => {
  if (!c.rendered) problems.push(`canvas ${k} (${c.kind}) not rendered`);
  else if (c.ink < 200) problems.push(`canvas ${k} (${c.kind}) is blank (${c.ink} inked samples)`);
});

// Hover the middle of the first δ(t) plot: the readout names t and the relay state.
const first = await page.$("div.iplot canvas[data-kind=d]");
await first.scrollIntoViewIfNeeded();
const box = await first.boundingBox();
await page.mouse.move(box.x + box.width * 0.5, box.y + box.height * 0.5);
const readout = await page.$eval("div.iplot .readout", (e) => e.textContent);
if (!/t = .* s .*δ = .*relay: /.test(readout)) problems.push("hover readout not updated: " + readout);
// Zoom in with the wheel and reset with a double click: no errors.
await page.mouse.wheel(0, -300);
await page.mouse.dblclick(box.x + box.width * 0.5, box.y + box.height * 0.5);

await page.evaluate(() => window.scrollTo(0, 0));
await page.screenshot({ path: shots + "/report-first-screen.png" });
// The sticky navigation bar would cover element screenshots.
await page.addStyleTag({ content: "nav{position:static}" });
const overlay = await page.$("section#case-a div.row figure");
if (!overlay) problems.push("no Case A overlay figure");
else await overlay.screenshot({ path: shots + "/report-case-a-overlay.png" });
const panel = await page.$("section#case-a div.iplot");
if (panel) await panel.screenshot({ path: shots + "/report-case-a-interactive.png" });

await browser.close();
console.log(`browser check: ${canvases.length} interactive plots, ${problems.length} problems`);
if (problems.length) { problems.forEach((p) => console.error("  " + p)); process.exit(1); }
