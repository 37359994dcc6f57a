// The browser page's script (bundled offline by esbuild into dist/page.bundle.js): Foxglove's
// protocol client over the browser's WebSocket, the opening force and phase decoded from CDR
// with Foxglove's ROS 2 decoder, shown as numbers and a live plot against the simulated time
// (the odometry stamp of the tick). The live_view address is
// the page's ?url= query parameter.
"use strict";

const { FoxgloveClient } = require("@foxglove/ws-protocol");
const { decoderFor, SUBPROTOCOLS } = require("./decode");

const url = new URLSearchParams(window.location.search).get("url") || "ws://127.0.0.1:8765";
const $ = (id) => document.getElementById(id);
const points = []; // [simulated time s, force N]
let stampS = null; // the stamp of the tick's odometry, published before its force
let peak = null;
let count = 0;

$("url").textContent = url;
const client = new FoxgloveClient({
  ws: new WebSocket(url, SUBPROTOCOLS),
});
const handlers = new Map();
client.on("open", () => ($("status").textContent = "connected"));
client.on("close", () => ($("status").textContent = "disconnected"));
client.on("advertise", (channels) => {
  for (const channel of channels) {
    const decode = decoderFor(channel);
    if (channel.topic.endsWith("/opening_force")) {
      handlers.set(client.subscribe(channel.id), (data) => showForce(decode(data).data));
    } else if (channel.topic.endsWith("/odometry")) {
      handlers.set(client.subscribe(channel.id), (data) => {
        const stamp = decode(data).header.stamp;
        stampS = stamp.sec + stamp.nanosec * 1e-9;
      });
    } else if (channel.topic.endsWith("/phase")) {
      handlers.set(client.subscribe(channel.id), (data) => ($("phase").textContent = decode(data).data));
    }
  }
  $("status").textContent = `connected, ${channels.length} channels`;
});
client.on("message", ({ subscriptionId, timestamp, data }) => {
  const handle = handlers.get(subscriptionId);
  if (handle) {
    handle(data, timestamp);
  }
});

function showForce(force) {
  count += 1;
  peak = peak === null ? force : Math.max(peak, force);
  $("force").textContent = force.toFixed(1);
  $("force").dataset.value = String(force);
  $("peak").textContent = peak.toFixed(1);
  $("peak").dataset.value = String(peak);
  $("count").textContent = String(count);
  if (stampS !== null) {
    points.push([stampS, force]);
  }
  if (!drawPending) {
    drawPending = true;
    window.requestAnimationFrame(draw); // once a frame, not once a message
  }
}

let drawPending = false;

function draw() {
  drawPending = false;
  const canvas = $("plot");
  const g = canvas.getContext("2d");
  const w = canvas.width;
  const h = canvas.height;
  g.clearRect(0, 0, w, h);
  if (points.length < 2) {
    return;
  }
  const t0 = points[0][0];
  const span = Math.max(points[points.length - 1][0] - t0, 1e-3);
  const top = Math.max(peak, 1) * 1.1;
  g.strokeStyle = "#bbb";
  g.fillStyle = "#444";
  g.font = "12px sans-serif";
  for (let k = 0; k <= 4; k += 1) {
    const y = h - 20 - ((h - 30) * k) / 4;
    g.beginPath();
    g.moveTo(50, y);
    g.lineTo(w - 10, y);
    g.stroke();
    g.fillText(((top * k) / 4).toFixed(0), 4, y + 4);
  }
  g.fillText(`simulated time since line stretch, s (0 to ${span.toFixed(2)})`, w / 2 - 120, h - 4);
  g.strokeStyle = "#e15759";
  g.lineWidth = 2;
  g.beginPath();
  points.forEach(([t, f], i) => {
    const x = 50 + ((w - 60) * (t - t0)) / span;
    const y = h - 20 - ((h - 30) * f) / top;
    if (i === 0) {
      g.moveTo(x, y);
    } else {
      g.lineTo(x, y);
    }
  });
  g.stroke();
}
