// SPDX-License-Identifier: Apache-2.0
// The live panel in a real browser: Debian's Chromium, headless, driven by puppeteer-core (npm).
// Usage: node panel_in_chromium.mjs HEHPA_EMU SOURCE_DIR ARTIFACTS_DIR
//
// During a real-time sim with --live 0 the page (opened without the token) shows the run running,
// its four plots (canvases) gain points, and a fault button press is refused; with the token typed
// in, the press starts the `trigger: bus` fault: the page shows it active, and the trace holds it
// from the step its event in summary.json names, after the one refused press made no event. A
// SIGINT ends the run, and the page says interrupted. Screenshots go to ARTIFACTS_DIR (live-panel-*.png).
import fs from "node:fs";
import os from "node:os";
import path from "node:path";
import puppeteer from "puppeteer-core";

import {Checks, readTrace, sleep, startEmu} from "./common.mjs";

const [emu, source, artifacts] = process.argv.slice(2);
const work = fs.mkdtempSync(path.join(os.tmpdir(), "hehpa-panel-"));
fs.mkdirSync(artifacts, {recursive: true});
const checks = new Checks();
const check = (ok, what) => checks.check(ok, what);

const browser = await puppeteer.launch({
  executablePath: "/usr/bin/chromium",
  headless: true,
  // The flags this machine's closed network needs (no background connections), and root's sandbox.
  args: ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
         "--disable-component-update", "--disable-sync", `--user-data-dir=${path.join(work, "profile")}`],
});
const out = path.join(work, "run");
// A run longer than the test needs (a loaded machine, a sanitizer build): SIGINT ends it once the
// checks are done, as Ctrl-C would.
const {child, live: started, done} = startEmu(emu, ["sim", "--mode", "realtime", "--on-overrun", "warn", "--duration",
                                                    "60", "--scenario", path.join(source, "tests/live/live-faults.yaml"),
                                                    "--live", "0", "--out", out, "-q"]);
let interrupted = false;
const interrupt = () => {  // once: a second SIGINT ends hehpa-emu at once, without its outputs
  if (!interrupted) child.kill("SIGINT");
  interrupted = true;
};
const live = await started;

try {
  const page = await browser.newPage();
  await page.setViewport({width: 1200, height: 900});
  const pageErrors = [];
  page.on("pageerror", (e) => pageErrors.push(String(e)));
  await page.goto(`http://127.0.0.1:${live.port}/`, {waitUntil: "load", timeout: 10000});
  const start = '#fault-buttons button[data-action="start"][data-fault="0"]';
  await page.waitForSelector(start, {timeout: 5000});
  await page.waitForSelector('#state[data-state="running"]', {timeout: 5000});
  const points = () => page.$eval("#plots", (e) => Number(e.dataset.points));
  const before = await points();
  await sleep(600);
  const after = await points();
  check(after >= before + 15, `the plots did not update: ${before} then ${after} points in 0.6 s at 50 Hz`);
  check((await page.$$("#plots canvas")).length === 4, "the panel does not draw its four plots");
  await page.screenshot({path: path.join(artifacts, "live-panel-running.png")});

  await page.click(start);  // no token
  await page.waitForFunction(
      () => [...document.querySelectorAll("#messages .level-2")].some((e) => /refused.*token/.test(e.textContent)),
      {timeout: 10000});
  await page.type("#token", live.token);
  await page.click(start);
  await page.waitForFunction(
      () => [...document.querySelectorAll("#messages .level-0")].some((e) => /start sent/.test(e.textContent)),
      {timeout: 10000});
  await page.waitForFunction(() => /push/.test(document.getElementById("faults-active").textContent),
                             {timeout: 10000});
  await page.screenshot({path: path.join(artifacts, "live-panel-fault.png")});
  interrupt();
  await page.waitForSelector('#state[data-state="interrupted"]', {timeout: 10000});
  check(pageErrors.length === 0, `errors in the page: ${pageErrors}`);
} catch (e) {
  checks.fail(e);
}
interrupt();  // if a check above failed before it was sent
const {code, stderr} = await done;
await browser.close();
check(code === 130, `hehpa-emu: exit ${code} (130 expected, SIGINT): ${stderr}`);
try {
  const summary = JSON.parse(fs.readFileSync(path.join(out, "summary.json"), "utf8"));
  const events = summary.events.filter((e) => e.what === "fault command: start push");
  check(events.length === 1, `${events.length} start events for push (one press was refused): ${JSON.stringify(summary.events)}`);
  check(summary.live.fault_commands === 1 && summary.live.fault_commands_refused === 1,
        `summary.json live: ${JSON.stringify(summary.live)}`);
  const trace = readTrace(path.join(out, "trace.csv"));
  const faults = trace.column("faults");
  const first = trace.rows.findIndex((r) => (r[faults] & 1) === 1);
  check(events.length === 1 && first === events[0].step,
        `the trace shows push from step ${first}, its event is at step ${events.length ? events[0].step : "-"}`);
} catch (e) {
  checks.fail(e);
}
checks.finish(work, `the panel plots the run live, refuses a fault press without the token and starts it with; screenshots in ${artifacts}`);
