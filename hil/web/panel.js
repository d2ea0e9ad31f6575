// SPDX-License-Identifier: Apache-2.0
// The live panel: a Foxglove WebSocket protocol client (subprotocol foxglove.websocket.v1) on the
// page's own host. It plots the last seconds of the run with uPlot, shows its state and counters,
// and offers a button per `trigger: bus` fault, which publishes {fault, start, token} on
// /fault_command; the server refuses a command without the run's token.
"use strict";

const WINDOW_S = 5;  // the plots show this much of the run
const PLOTS = [
  {title: "acceleration [m/s\u00b2]", series: [["a_P", "state", 1], ["a_T", "reference", 1]]},
  {title: "pressure [bar]", series: [["p_B", "state", 1e-5], ["p_S", "state", 1e-5]]},
  {title: "spool position [mm]", series: [["x_SV", "state", 1e3], ["x_PC", "state", 1e3]]},
  {title: "valve command [V]", series: [["u_s", "valves", 1], ["u_PC", "valves", 1]]},
];
const COLOURS = ["#1f77b4", "#d62728"];

const $ = (id) => document.getElementById(id);
const params = new URLSearchParams(location.search);
$("token").value = params.get("token") || "";

const topics = {};         // channel id -> topic
const subscriptions = {};  // subscription id -> topic
let latest = {};           // topic -> its newest message
let faults = [];
let faultChannel = null;   // our client channel for /fault_command, once advertised
const data = PLOTS.map((p) => [[], ...p.series.map(() => [])]);
const plots = PLOTS.map((p) => {
  const div = document.createElement("div");
  $("plots").appendChild(div);
  return new uPlot({
    title: p.title, width: 520, height: 220,
    scales: {x: {time: false}},
    axes: [{label: "t [s]"}, {}],
    series: [{label: "t"}, ...p.series.map(([name], i) => ({label: name, stroke: COLOURS[i], width: 1.5}))],
  }, data[PLOTS.indexOf(p)], div);
});

function message(level, text) {
  const line = document.createElement("div");
  line.className = "level-" + level;
  line.textContent = text;
  $("messages").prepend(line);
}

function append(t) {
  PLOTS.forEach((p, i) => {
    const d = data[i];
    d[0].push(t);
    p.series.forEach(([name, topic, scale], j) => {
      const v = latest[topic] ? latest[topic][name] : null;
      d[j + 1].push(v === null || v === undefined ? null : v * scale);
    });
    while (d[0].length > 0 && d[0][0] < t - WINDOW_S) d.forEach((column) => column.shift());
  });
  $("plots").dataset.points = String(Number($("plots").dataset.points) + 1);
}

let drawPending = false;
function draw() {
  if (drawPending) return;
  drawPending = true;
  requestAnimationFrame(() => {
    drawPending = false;
    plots.forEach((plot, i) => plot.setData(data[i]));
  });
}

function setState(state) {
  $("state").textContent = state.replace("_", " ");
  $("state").dataset.state = state;
}

function onData(topic, m) {
  latest[topic] = m;
  if (topic === "reference") {  // the last of state, valves, reference: the sample is whole
    append(m.t);
    draw();
    $("time").textContent = "t = " + m.t.toFixed(3) + " s";
  } else if (topic === "status") {
    setState(m.state);
  } else if (topic === "diagnostics") {
    $("rejected").textContent = m.rejected_total;
    $("watchdog").textContent = m.watchdog_trips;
  } else if (topic === "realtime") {
    $("overruns").textContent = m.overruns;
    $("execution").textContent = m.execution_us === null ? "\u2013" : m.execution_us.toFixed(1);
  } else if (topic === "faults") {
    $("faults-active").textContent = m.active.length ? m.active.join(", ") : "none";
    document.querySelectorAll("#fault-buttons button").forEach((b) => {
      b.dataset.active = String(((m.mask >> Number(b.dataset.fault)) & 1) === 1);
    });
  }
}

const socket = new WebSocket("ws://" + location.host + "/", ["foxglove.websocket.v1"]);
socket.binaryType = "arraybuffer";
socket.onopen = () => { $("connection").textContent = "connected"; };
socket.onclose = () => { $("connection").textContent = "disconnected"; };
socket.onmessage = (event) => {
  if (typeof event.data !== "string") {
    const view = new DataView(event.data);
    if (view.getUint8(0) !== 1) return;  // time messages: the data carry t
    const topic = subscriptions[view.getUint32(1, true)];
    const m = JSON.parse(new TextDecoder().decode(new Uint8Array(event.data, 13)));
    if (topic) onData(topic.slice(1), m);
    return;
  }
  const m = JSON.parse(event.data);
  if (m.op === "serverInfo") {
    faults = JSON.parse((m.metadata || {}).faults || "[]");
    makeButtons();
  } else if (m.op === "advertise") {
    const wanted = [];
    m.channels.forEach((c) => {
      topics[c.id] = c.topic;
      subscriptions[c.id] = c.topic;  // one subscription per channel, with the channel's id
      wanted.push({id: c.id, channelId: c.id});
    });
    socket.send(JSON.stringify({op: "subscribe", subscriptions: wanted}));
  } else if (m.op === "status") {
    message(m.level, m.message);
  }
};

function makeButtons() {
  const box = $("fault-buttons");
  box.textContent = "";
  const commandable = faults.filter((f) => f.bus_trigger);
  if (!commandable.length) {
    box.textContent = "no fault with trigger: bus in this run's scenario";
    return;
  }
  commandable.forEach((f) => {
    ["start", "stop"].forEach((action) => {
      const b = document.createElement("button");
      b.textContent = action + " " + f.name + " (" + f.kind + ")";
      b.dataset.fault = String(f.index);
      b.dataset.action = action;
      b.onclick = () => sendFault(f.index, action === "start");
      box.appendChild(b);
    });
  });
}

function sendFault(index, start) {
  if (faultChannel === null) {
    faultChannel = 1;
    socket.send(JSON.stringify({op: "advertise", channels: [
      {id: faultChannel, topic: "/fault_command", encoding: "json", schemaName: "hehpa.FaultCommand"}]}));
  }
  const payload = new TextEncoder().encode(JSON.stringify({fault: index, start: start, token: $("token").value}));
  const frame = new Uint8Array(5 + payload.length);
  frame[0] = 1;
  new DataView(frame.buffer).setUint32(1, faultChannel, true);
  frame.set(payload, 5);
  socket.send(frame);
}
