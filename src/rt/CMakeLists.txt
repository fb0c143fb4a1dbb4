# ctracc_rt: loop timing, scheduling set-up, SPSC ring, latency statistics (docs/ARCHITECTURE.md, "Modules").
ctracc_module(rt
  SOURCES
    latency_histogram.cpp
    loop_statistics.cpp
    periodic_timer.cpp
    rt_thread.cpp
    scheduling.cpp
    spsc_ring.cpp
  PUBLIC_DEPS Threads::Threads)
