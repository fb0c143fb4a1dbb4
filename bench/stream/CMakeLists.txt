# Not a Google Benchmark: the setpoint stream's round trip beside a loopback ping-pong (own main;
# bench/scripts/stream_latency runs it against ctraccd).
ctracc_add_bench(bench_stream_latency SOURCES stream_latency.cpp LIBS ctracc::client)
