// SPDX-License-Identifier: Apache-2.0
// The live view through a client no one here wrote: Foxglove's @foxglove/ws-protocol (npm) on the
// `ws` WebSocket. Usage: node foxglove_client.mjs HEHPA_EMU SOURCE_DIR
//
// 1. A real-time sim with --live 0: the client lists the nine channels and their JSON schemas,
//    subscribes to all, and every message it gets matches trace.csv's row of the same step (the
//    sensors the *_meas columns), its timestamp is the step times the step size, and the messages
//    come every --live-hz period; the status channel says running, then stopped.
// 2. Fault commands: one without the token is refused (a status message, no fault), one with it
//    starts the `trigger: bus` fault, which the trace shows from the step its event in summary.json
//    names (the plant's next step); /faults showed it too.
// 3. A stalled client (it subscribes, then stops reading) at --live-hz 1000: the run's execution
//    time percentiles stay those of the same run without --live (within noise: the median within
//    2x + 2 us, p99 within 3x + 5 us), and summary.json counts the messages it missed.
// Exit 0 when every check holds; otherwise each failed check is printed and the exit is 1.
import fs from "node:fs";
import os from "node:os";
import path from "node:path";
import foxglove from "@foxglove/ws-protocol";
import WebSocket from "ws";

import {Checks, readTrace, sleep, startEmu} from "./common.mjs";

const {FoxgloveClient} = foxglove;

const [emu, source] = process.argv.slice(2);
const scenario = path.join(source, "tests/live/live-faults.yaml");
const work = fs.mkdtempSync(path.join(os.tmpdir(), "hehpa-live-"));
const checks = new Checks();
const check = (ok, what) => checks.check(ok, what);
const start = (args) => startEmu(emu, args);
const STEP_NS = 100000n;

async function watchedRun() {
  const out = path.join(work, "watched");
  const run = start(["sim", "--mode", "realtime", "--on-overrun", "warn", "--duration", "3", "--scenario", scenario,
                     "--live", "0", "--live-hz", "50", "--out", out, "-q"]);
  const {port, token} = await run.live;
  const client = new FoxgloveClient({ws: new WebSocket(`ws://127.0.0.1:${port}`, [FoxgloveClient.SUPPORTED_SUBPROTOCOL])});
  const channels = new Map();     // channel id -> channel
  const bySubscription = new Map();
  const messages = {};            // topic -> [{timestamp, m}]
  const statuses = [];
  let serverInfo = null;
  client.on("serverInfo", (info) => { serverInfo = info; });
  client.on("status", (s) => statuses.push(s));
  client.on("advertise", (list) => {
    for (const c of list) {
      channels.set(c.id, c);
      bySubscription.set(client.subscribe(c.id), c.topic);
    }
  });
  client.on("message", ({subscriptionId, timestamp, data}) => {
    const topic = bySubscription.get(subscriptionId);
    const m = JSON.parse(new TextDecoder().decode(data));
    (messages[topic] ||= []).push({timestamp, m});
  });
  await sleep(400);
  // Without the token: refused. With it: the bus-triggered fault 0 starts.
  const publish = client.advertise({topic: "/fault_command", encoding: "json", schemaName: "hehpa.FaultCommand"});
  const send = (body) => client.sendMessage(publish, new TextEncoder().encode(JSON.stringify(body)));
  send({fault: 0, start: true, token: "0".repeat(32)});
  send({fault: 1, start: true, token});  // a time-triggered fault: not a client's to start
  await sleep(200);
  send({fault: 0, start: true, token});
  const {code, stderr} = await run.done;
  check(code === 0, `the watched run: exit ${code}: ${stderr}`);
  await sleep(100);

  check(serverInfo && serverInfo.capabilities.includes("clientPublish"), "serverInfo lacks clientPublish");
  const topics = [...channels.values()].map((c) => c.topic).sort();
  const expected = ["/controller", "/diagnostics", "/faults", "/realtime", "/reference", "/sensors", "/state",
                    "/status", "/valves"];
  check(JSON.stringify(topics) === JSON.stringify(expected), `channels: ${topics}`);
  for (const c of channels.values()) {
    const schema = JSON.parse(c.schema);
    check(c.encoding === "json" && c.schemaEncoding === "jsonschema" && schema.properties && schema.properties.t,
          `${c.topic}: not a JSON schema with a t: ${c.schema.slice(0, 80)}`);
  }
  const stateSchema = JSON.parse([...channels.values()].find((c) => c.topic === "/state").schema);
  check(/\[Pa\]/.test(stateSchema.properties.p_B.description), `p_B's schema has no unit: ${stateSchema.properties.p_B.description}`);

  const trace = readTrace(path.join(out, "trace.csv"));
  const at = (m) => trace.rows[m.k];  // one row per step, from k = 0
  const compare = (topic, fields) => {
    const list = messages[topic] || [];
    check(list.length >= 120, `${topic}: ${list.length} messages in 3 s at 50 Hz`);
    let mismatches = 0;
    for (const {timestamp, m} of list) {
      const row = at(m);
      if (!row || row[trace.column("t")] !== m.t) { mismatches++; continue; }
      if (timestamp !== BigInt(m.k) * STEP_NS) mismatches++;
      for (const [field, column] of fields) {
        const v = row[trace.column(column)];
        if (m[field] !== v) mismatches++;
      }
    }
    check(mismatches === 0, `${topic}: ${mismatches} values differ from trace.csv's rows`);
    const ks = list.map(({m}) => m.k);
    check(ks.every((k, i) => k % 200 === 0 && (i === 0 || k - ks[i - 1] === 200)),
          `${topic}: not every 200th step (50 Hz at 10 kHz): ${ks.slice(0, 5)}`);
  };
  compare("/state", ["x_P", "v_P", "a_P", "p_B", "p_S", "x_SV", "x_PC", "Phi_D"].map((n) => [n, n]));
  compare("/sensors", ["a_P", "v_P", "x_P", "p_B", "p_S", "x_SV", "x_PC"].map((n) => [n, n + "_meas"]));
  compare("/valves", [["u_s", "u_s"], ["u_PC", "u_PC"]]);
  compare("/reference", [["a_T", "a_T"], ["v_T", "v_T"], ["x_T", "x_T"]]);
  compare("/faults", [["mask", "faults"]]);
  const states = (messages["/status"] || []).map(({m}) => m.state);
  check(states.includes("running") && states[states.length - 1] === "stopped", `/status: ${[...new Set(states)]}`);

  const refused = statuses.filter((s) => s.level === 2 && /refused/.test(s.message));
  check(refused.length === 2 && /token/.test(refused[0].message) && /trigger: bus/.test(refused[1].message),
        `the commands without the token and for a timed fault were not both refused: ${JSON.stringify(statuses)}`);
  check(statuses.some((s) => s.level === 0 && /fault 0 \(push\): start sent/.test(s.message)),
        `the command with the token was not taken: ${JSON.stringify(statuses)}`);
  const summary = JSON.parse(fs.readFileSync(path.join(out, "summary.json"), "utf8"));
  const event = summary.events.find((e) => e.what === "fault command: start push");
  check(event !== undefined, `no fault command event in summary.json: ${JSON.stringify(summary.events.slice(0, 5))}`);
  if (event) {
    const faults = trace.column("faults");
    const first = trace.rows.findIndex((r) => (r[faults] & 1) === 1);
    // The command reached the plant at the I/O instant before the event's step; the fault acts from it.
    check(first === event.step, `fault 0 acts from step ${first}, its command's event is at step ${event.step}`);
    check((messages["/faults"] || []).some(({m}) => m.active.includes("push")), "/faults never showed push active");
  }
  check(summary.live.fault_commands === 1 && summary.live.fault_commands_refused === 2,
        `summary.json live: ${JSON.stringify(summary.live)}`);
  client.close();
}

async function stalledClient() {
  const base = start(["sim", "--mode", "realtime", "--on-overrun", "warn", "--duration", "3", "--trace", "off",
                      "--out", path.join(work, "base"), "-q"]);
  const baseEnd = await base.done;
  check(baseEnd.code === 0, `the run without --live: exit ${baseEnd.code}: ${baseEnd.stderr}`);
  const out = path.join(work, "stalled");
  const run = start(["sim", "--mode", "realtime", "--on-overrun", "warn", "--duration", "3", "--trace", "off",
                     "--live", "0", "--live-hz", "1000", "--out", out, "-q"]);
  const {port} = await run.live;
  const ws = new WebSocket(`ws://127.0.0.1:${port}`, ["foxglove.websocket.v1"]);
  ws.on("message", (data, binary) => {
    if (binary) return;
    const m = JSON.parse(data.toString());
    if (m.op !== "advertise") return;
    ws.send(JSON.stringify({op: "subscribe", subscriptions: m.channels.map((c) => ({id: c.id, channelId: c.id}))}));
    setTimeout(() => ws._socket.pause(), 50);  // stalled: reads nothing more
  });
  const end = await run.done;
  check(end.code === 0, `the run with a stalled client: exit ${end.code}: ${end.stderr}`);
  ws.terminate();
  const a = JSON.parse(fs.readFileSync(path.join(work, "base", "summary.json"), "utf8")).realtime.execution_us;
  const summary = JSON.parse(fs.readFileSync(path.join(out, "summary.json"), "utf8"));
  const b = summary.realtime.execution_us;
  console.log(`execution [us] p50/p99/p99.9: without --live ${a.p50}/${a.p99}/${a.p999}, ` +
              `with a stalled client at 1 kHz ${b.p50}/${b.p99}/${b.p999}; live: ${JSON.stringify(summary.live)}`);
  check(b.p50 <= 2 * a.p50 + 2 && b.p99 <= 3 * a.p99 + 5,
        `a stalled client slowed the run: p50 ${a.p50} -> ${b.p50} us, p99 ${a.p99} -> ${b.p99} us`);
  check(summary.live.dropped_for_slow_clients > 0, `the stalled client's missed messages were not counted: ${JSON.stringify(summary.live)}`);
  check(summary.live.dropped_at_handoff === 0, `samples dropped at the hand-off: ${JSON.stringify(summary.live)}`);
}

try {
  await watchedRun();
  await stalledClient();
} catch (e) {
  checks.fail(e);
}
checks.finish(work, "the Foxglove client lists, subscribes and gets the trace's values; commands need the token; a stalled client costs nothing");
