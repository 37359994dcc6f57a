// One decoder per channel, from the channel's own ros2msg schema: Foxglove's parser
// (@foxglove/rosmsg) and CDR reader (@foxglove/rosmsg2-serialization), as Foxglove decodes a
// ROS 2 channel, and the subprotocols to offer. Shared by the Node.js client and the browser page.
"use strict";

const { parse } = require("@foxglove/rosmsg");
const { FoxgloveClient } = require("@foxglove/ws-protocol");
const { MessageReader } = require("@foxglove/rosmsg2-serialization");

/**
 * The WebSocket subprotocols a client offers. The Foxglove SDK (live_view's server) speaks
 * `foxglove.sdk.v1`, the same protocol as ws-protocol's `foxglove.websocket.v1` under a new
 * name; @foxglove/ws-protocol leaves the handshake to the WebSocket, so offering both lets
 * its client talk to the SDK and to an older server alike.
 */
const SUBPROTOCOLS = ["foxglove.sdk.v1", FoxgloveClient.SUPPORTED_SUBPROTOCOL];

/** A function from the CDR bytes of a channel's messages to plain objects. */
function decoderFor(channel) {
  if (channel.encoding !== "cdr" || channel.schemaEncoding !== "ros2msg") {
    throw new Error(
      `${channel.topic}: encoding ${channel.encoding}, schema ${channel.schemaEncoding}; ` +
        "expected cdr and ros2msg",
    );
  }
  const reader = new MessageReader(parse(channel.schema, { ros2: true }));
  return (data) => reader.readMessage(data);
}

module.exports = { decoderFor, SUBPROTOCOLS };
