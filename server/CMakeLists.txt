# The HTTP and WebSocket edge; filled by the REST and WebSocket work.
