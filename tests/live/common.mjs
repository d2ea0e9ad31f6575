// SPDX-License-Identifier: Apache-2.0
// What the live view's Node tests share: starting hehpa-emu and reading its live line, trace.csv,
// and the list of failed checks that decides the exit.
import {spawn} from "node:child_process";
import fs from "node:fs";

export const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

// Starts `emu args`. `live` resolves with {port, token} once its live line is on stderr (and rejects
// when the process ends first); `done` with {code, stderr} when it exits.
export function startEmu(emu, args) {
  const child = spawn(emu, args, {stdio: ["ignore", "pipe", "pipe"]});
  let stderr = "";
  const done = new Promise((resolve) => child.on("exit", (code) => resolve({code, stderr})));
  const live = new Promise((resolve, reject) => {
    child.stderr.on("data", (chunk) => {
      stderr += chunk;
      const m = /live view: http:\/\/127\.0\.0\.1:(\d+)\/\?token=([0-9a-f]{32})/.exec(stderr);
      if (m) resolve({port: Number(m[1]), token: m[2]});
    });
    done.then(({code}) => reject(new Error(`hehpa-emu ${args.join(" ")} ended (exit ${code}) before its live line: ${stderr}`)));
  });
  live.catch(() => {});  // a run without --live never prints the line
  child.stdout.resume();
  return {child, live, done};
}

// trace.csv as numbers: a row per step from k = 0, `column(name)` the index of a column.
export function readTrace(file) {
  const lines = fs.readFileSync(file, "utf8").trim().split("\n");
  const names = lines[0].split(",").map((h) => h.split("[")[0]);
  const rows = lines.slice(1).map((l) => l.split(",").map(Number));
  return {names, rows, column: (name) => names.indexOf(name)};
}

// The failed checks: `check` records one, `fail` an exception; `finish` removes `work`, prints them
// and exits 1, or prints `passed` and exits 0.
export class Checks {
  constructor() { this.problems = []; }
  check(ok, what) { if (!ok) this.problems.push(what); }
  fail(error) { this.problems.push(String(error.stack || error)); }
  finish(work, passed) {
    fs.rmSync(work, {recursive: true, force: true});
    if (this.problems.length) {
      for (const p of this.problems) console.log("FAIL: " + p);
      process.exit(1);
    }
    console.log(passed);
    process.exit(0);
  }
}
