// Reads the browser page through Chromium's DevTools protocol (the `ws` package as its
// client): the page's shown values, and a screenshot on request.
//
//   node probe.js DEVTOOLS_ACTIVE_PORT_FILE
//
// The file is the one Chromium writes into its --user-data-dir when started with
// --remote-debugging-port=0 (its first line is the port). Every 100 ms prints one JSON line
// {"status", "force", "peak", "phase", "count"} (the texts and data-value attributes on the
// page); a line "shot FILE" on stdin saves a PNG screenshot of the page to FILE and prints
// {"event":"shot"}; "stop" or the end of stdin exits.
"use strict";

const fs = require("fs");
const http = require("http");
const WebSocket = require("ws");

const [portFile] = process.argv.slice(2);
const port = fs.readFileSync(portFile, "utf8").split("\n")[0].trim();

function getJson(path) {
  return new Promise((resolve, reject) => {
    http
      .get({ host: "127.0.0.1", port, path }, (res) => {
        let body = "";
        res.on("data", (c) => (body += c));
        res.on("end", () => resolve(JSON.parse(body)));
      })
      .on("error", reject);
  });
}

const READ = `JSON.stringify((() => {
  const el = (id) => document.getElementById(id);
  const value = (id) => (el(id) && el(id).dataset.value !== undefined ? Number(el(id).dataset.value) : null);
  return {status: el('status') && el('status').textContent, force: value('force'), peak: value('peak'),
          shownPeak: el('peak') && el('peak').textContent, phase: el('phase') && el('phase').textContent,
          count: el('count') && Number(el('count').textContent)};
})())`;

async function main() {
  let targets = await getJson("/json/list");
  const page = targets.find((t) => t.type === "page");
  const cdp = new WebSocket(page.webSocketDebuggerUrl);
  await new Promise((resolve) => cdp.on("open", resolve));
  let next = 1;
  const pending = new Map();
  cdp.on("message", (raw) => {
    const reply = JSON.parse(raw);
    if (pending.has(reply.id)) {
      pending.get(reply.id)(reply);
      pending.delete(reply.id);
    }
  });
  const call = (method, params = {}) =>
    new Promise((resolve) => {
      const id = next++;
      pending.set(id, resolve);
      cdp.send(JSON.stringify({ id, method, params }));
    });

  const timer = setInterval(async () => {
    const reply = await call("Runtime.evaluate", { expression: READ, returnByValue: true });
    if (reply.result && reply.result.result && typeof reply.result.result.value === "string") {
      process.stdout.write(reply.result.result.value + "\n");
    }
  }, 100);

  let buffered = "";
  process.stdin.on("data", async (chunk) => {
    buffered += chunk.toString();
    let newline;
    while ((newline = buffered.indexOf("\n")) >= 0) {
      const line = buffered.slice(0, newline).trim();
      buffered = buffered.slice(newline + 1);
      if (line.startsWith("shot ")) {
        const shot = await call("Page.captureScreenshot", { format: "png" });
        fs.writeFileSync(line.slice(5), Buffer.from(shot.result.data, "base64"));
        process.stdout.write(JSON.stringify({ event: "shot" }) + "\n");
      } else if (line === "stop") {
        clearInterval(timer);
        process.exit(0);
      }
    }
  });
  process.stdin.on("end", () => process.exit(0));
}

main().catch((error) => {
  console.error(String(error));
  process.exit(1);
});
