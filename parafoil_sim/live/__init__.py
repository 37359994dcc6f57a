"""The live view: the node's topics on Foxglove's WebSocket protocol (``live_view``)."""
