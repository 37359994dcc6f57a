// An independent client of live_view: Foxglove's own WebSocket protocol client
// (@foxglove/ws-protocol) over the `ws` package, subscribing to every channel it is offered
// and decoding every message with Foxglove's ROS 2 decoder (decode.js).
//
//   node client.js URL [--stall]
//
// Prints one JSON line per event on stdout: {"event":"subscribed","channels":[...]} once every
// advertised channel is subscribed; {"event":"phase","data":...} for each phase message; then,
// on a line "report" on stdin, {"event":"summary", ...}: messages and decode failures
// per topic, the first decoded message of each topic, every phase received, the largest
// opening force; a line "stop" (or SIGTERM) prints it once more and exits. With --stall it subscribes and then never reads its socket again (a stuck
// client): the summary then says what little it read before.
"use strict";

const { FoxgloveClient } = require("@foxglove/ws-protocol");
const WebSocket = require("ws");
const { decoderFor, SUBPROTOCOLS } = require("./decode");

const url = process.argv[2];
const stall = process.argv.includes("--stall");
if (!url) {
  console.error("usage: node client.js URL [--stall]");
  process.exit(2);
}

const socket = new WebSocket(url, SUBPROTOCOLS);
const client = new FoxgloveClient({ ws: socket });
const bySubscription = new Map(); // subscription id -> {topic, decode}
const counts = {};
const failures = {};
const first = {};
const phases = [];
let largestForce = null;
let subscribedOnce = false;

function emit(event) {
  process.stdout.write(JSON.stringify(event, (_, v) => (typeof v === "bigint" ? v.toString() : v)) + "\n");
}

client.on("advertise", (channels) => {
  for (const channel of channels) {
    const decode = decoderFor(channel);
    const id = client.subscribe(channel.id);
    bySubscription.set(id, { topic: channel.topic, decode, schemaName: channel.schemaName });
    counts[channel.topic] = 0;
    failures[channel.topic] = 0;
  }
  if (!subscribedOnce) {
    subscribedOnce = true;
    emit({
      event: "subscribed",
      channels: [...bySubscription.values()].map((s) => ({ topic: s.topic, schemaName: s.schemaName })),
    });
    if (stall) {
      // Never read again: the kernel's buffers fill and the server must drop or skip us.
      socket._socket.pause();
    }
  }
});

client.on("message", ({ subscriptionId, data }) => {
  const sub = bySubscription.get(subscriptionId);
  if (sub === undefined) {
    return;
  }
  let message;
  try {
    message = sub.decode(data);
  } catch (error) {
    failures[sub.topic] += 1;
    return;
  }
  counts[sub.topic] += 1;
  if (!(sub.topic in first)) {
    first[sub.topic] = message;
  }
  if (sub.topic.endsWith("/phase")) {
    phases.push(message.data);
    emit({ event: "phase", data: message.data });
  } else if (sub.topic.endsWith("/opening_force")) {
    largestForce = largestForce === null ? message.data : Math.max(largestForce, message.data);
  }
});

let closed = false;
client.on("close", () => {
  closed = true;
});
client.on("error", (error) => emit({ event: "error", message: String(error) }));

function report() {
  emit({ event: "summary", counts, failures, first, phases, largestForce, closed });
}

function finish() {
  report();
  process.exit(0);
}

process.on("SIGTERM", finish);
process.stdin.on("data", (chunk) => {
  const text = chunk.toString();
  if (text.includes("stop")) {
    finish();
  } else if (text.includes("report")) {
    report();
  }
});
