# ctracc_client: what an application links to stream setpoints to ctraccd (docs/STREAMING.md):
# the wire format, shared with the daemon, and the client. Depends on nothing else of ctracc.
ctracc_module(client
  SOURCES
    stream_protocol.cpp
    stream_client.cpp
  PRIVATE_DEPS fmt::fmt)

# The C++ example of docs/STREAMING.md, "Clients" (built, not installed).
add_subdirectory(examples)
