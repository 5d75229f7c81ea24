// Load X3D files in X_ITE inside Debian's Chromium and report, one JSON line per file, what the
// browser made of each: console messages, the scene graph's humanoids and routes, the rotations
// that ROUTEs drive at two moments, and a screenshot with the share of it the figure covers.
//
//   node xite.mjs --out DIR file.x3d ...
//
// A file is loaded into page.html, except a file ending in .html: that is a standalone page, opened
// as it is, loading its own scene, and page.html's report functions are injected into it once the
// scene has loaded, so the same report comes back.
//
// Judging is left to the caller (tests/test_browser.py). Nothing leaves 127.0.0.1: every other
// request is aborted, and the browser is the system's, never a downloaded one.
import fs from "node:fs";
import http from "node:http";
import os from "node:os";
import path from "node:path";
import { fileURLToPath } from "node:url";
import { chromium } from "playwright-core";

const here = path.dirname(fileURLToPath(import.meta.url));
const args = process.argv.slice(2);
let out = "screens";
const files = [];
for (let i = 0; i < args.length; i++) {
  if (args[i] === "--out") out = args[++i];
  else files.push(path.resolve(args[i]));
}
if (!files.length) {
  console.error("usage: node xite.mjs --out DIR file.x3d ...");
  process.exit(2);
}
fs.mkdirSync(out, { recursive: true });

const contentTypes = { ".html": "text/html", ".js": "text/javascript", ".mjs": "text/javascript",
  ".css": "text/css", ".x3d": "model/x3d+xml", ".x3dv": "model/x3d-vrml", ".wrl": "model/vrml",
  ".x3dj": "model/x3d+json", ".json": "application/json", ".png": "image/png", ".wasm": "application/wasm" };

function resolve(urlPath) {
  if (urlPath === "/page.html") return path.join(here, "page.html");
  if (urlPath.startsWith("/x_ite/")) return path.join(here, "node_modules", "x_ite", "dist", urlPath.slice(7));
  const match = urlPath.match(/^\/file\/(\d+)\/([^/]+)$/);
  if (match && files[Number(match[1])]) return path.join(path.dirname(files[Number(match[1])]), match[2]);
  return null;
}

const server = http.createServer((request, response) => {
  const file = resolve(decodeURIComponent(new URL(request.url, "http://localhost").pathname));
  if (!file || !fs.existsSync(file) || !fs.statSync(file).isFile()) {
    response.writeHead(404);
    response.end();
    return;
  }
  response.writeHead(200, { "Content-Type": contentTypes[path.extname(file)] || "application/octet-stream" });
  fs.createReadStream(file).pipe(response);
});
await new Promise(done => server.listen(0, "127.0.0.1", done));
const origin = `http://127.0.0.1:${server.address().port}`;

const profile = fs.mkdtempSync(path.join(os.tmpdir(), "poser2hanim-chromium-"));
const context = await chromium.launchPersistentContext(profile, {
  executablePath: process.env.CHROMIUM || "/usr/bin/chromium",
  headless: true,
  viewport: { width: 640, height: 480 },
  // no sandbox as root; no background traffic on a closed network; WebGL on the CPU
  args: ["--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--use-angle=swiftshader", "--enable-unsafe-swiftshader"],
});
await context.route(url => !url.href.startsWith(origin + "/"), route => route.abort());

const sleep = ms => new Promise(done => setTimeout(done, ms));

// page.html's own script: the report functions, for injecting into standalone pages
const reportScript = fs.readFileSync(path.join(here, "page.html"), "utf8").match(/<script>([\s\S]*?)<\/script>/)[1];

// A file that has not been looked at within this time is reported as timed out, and the next goes on.
const PER_FILE_MS = 90000;
const START_OF_CYCLE = 0.15;  // the salute has hardly begun by this fraction of its cycle
const HALF_HOLD = 0.2;  // the hand stays at the brow this far either side of mid-cycle

for (const [index, file] of files.entries()) {
  // one retry when a look times out: on a loaded machine a page can miss its deadline once
  let report = await lookAt(index, file);
  if (/timed out/.test(report.error || "")) report = await lookAt(index, file);
  process.stdout.write(JSON.stringify(report) + "\n");
}

await context.close();
server.close();
fs.rmSync(profile, { recursive: true, force: true });

async function lookAt(index, file) {
  const page = await context.newPage();
  page.setDefaultTimeout(PER_FILE_MS);
  const messages = [];
  page.on("console", m => messages.push({ type: m.type(), text: m.text() }));
  page.on("pageerror", e => messages.push({ type: "pageerror", text: String(e) }));
  page.on("requestfailed", r => messages.push({ type: "error", text: `request failed: ${r.url()}` }));
  page.on("response", r => { if (r.status() >= 400) messages.push({ type: "error", text: `HTTP ${r.status()} ${r.url()}` }); });
  const name = path.basename(file).replace(/\.[^.]+$/, "");
  const report = { file, name, loaded: false };
  let timer;
  const timeout = new Promise((_, fail) => { timer = setTimeout(() => fail(new Error(`timed out after ${PER_FILE_MS} ms`)), PER_FILE_MS); });
  try {
    await Promise.race([look(page, report, index, file, name), timeout]);
  } catch (error) {
    report.error = String(error.message || error).split("\n")[0];
  }
  clearTimeout(timer);
  report.console = messages;
  await page.close().catch(() => {});
  return report;
}

async function look(page, report, index, file, name) {
  const url = `${origin}/file/${index}/${encodeURIComponent(path.basename(file))}`;
  if (file.endsWith(".html")) {
    report.scene = await openPage(page, url);
  } else {
    await page.goto(`${origin}/page.html`, { waitUntil: "load" });
    await page.waitForFunction(() => window.X3D && X3D.getBrowser("#view"));
    report.scene = await page.evaluate(url => window.loadScene(url), url);
  }
  report.loaded = true;
  const cycle = Math.min(await page.evaluate(() => window.longestCycle()), 6);
  // the picture at the start of the cycle, when a salute is at rest, to compare with the hold
  const first = await shotAt(page, cycle, 0.02, START_OF_CYCLE);
  // eight looks at the routed rotations, spread over one cycle of the slowest TimeSensor, so a
  // slow page start cannot make every look fall into a pause of the motion
  report.rotations = [];
  report.jointLooks = [];  // every joint's pose at each look: a clip's period may divide the looks' span
  report.jointsAtStart = await page.evaluate(() => window.jointPoses());
  for (let look = 0; look < 8; look++) {
    await sleep(cycle ? 1000 * cycle / 8 : 150);
    report.rotations.push(await page.evaluate(() => window.routedRotations()));
    report.jointLooks.push(await page.evaluate(() => window.jointPoses()));
  }
  // every joint's pose at the end of the looks (an HAnimMotion drives joints without ROUTEs)
  report.joints = await page.evaluate(() => window.jointPoses());
  // the picture at mid-cycle, the salute's hold
  const shot = await shotAt(page, cycle, 0.5, HALF_HOLD);
  const screenshot = path.join(out, `${name}.x_ite.png`);
  fs.writeFileSync(screenshot, shot);
  report.screenshot = screenshot;
  report.coverage = await page.evaluate(png => window.coverage(png), shot.toString("base64"));
  report.changed = await page.evaluate(([a, b]) => window.changed(a, b), [first.toString("base64"), shot.toString("base64")]);
}

// The canvas when the slowest clock is at fraction `at` of its cycle (any time, without clocks). The
// clocks are paused for the screenshot, which on a busy machine can take longer than the pose lasts,
// and it is retaken if the pause still came more than `within` of a cycle from `at`.
async function shotAt(page, cycle, at, within) {
  let shot;
  for (let attempt = 0; attempt < 3; attempt++) {
    if (cycle) await page.waitForFunction(at => Math.abs(window.clockFraction() - at) < 0.03, at,
                                          { timeout: 2000 * cycle, polling: 20 }).catch(() => {});
    await page.evaluate(() => window.pauseClocks(true));
    await page.evaluate(() => new Promise(done => requestAnimationFrame(() => requestAnimationFrame(done))));
    const where = await page.evaluate(() => window.clockFraction());
    shot = await page.locator("x3d-canvas").screenshot();
    await page.evaluate(() => window.pauseClocks(false));
    if (!cycle || Math.abs(where - at) < within) break;
  }
  return shot;
}

// A standalone page: X_ITE tells the x3d-canvas "load" or "error" when the page's own scene is done.
// The events do not bubble and never reach the window, so a listener capturing them on the document,
// set before the page's scripts run, hears them.
async function openPage(page, url) {
  await page.addInitScript(() => {
    for (const kind of ["load", "error"])
      document.addEventListener(kind, event => {
        if (event.target.localName === "x3d-canvas") window.pageScene = kind;
      }, true);
  });
  await page.goto(url, { waitUntil: "load" });
  await page.waitForFunction(() => window.pageScene);
  if (await page.evaluate(() => window.pageScene) === "error") throw new Error("the page's scene failed to load");
  await page.addScriptTag({ content: reportScript });
  return await page.evaluate(() => window.describeScene());
}
