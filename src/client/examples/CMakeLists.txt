# ctracc-stream-circle: the C++ example of docs/STREAMING.md, "Clients". It links the client
# library alone, as an application would; built with the project, not installed.
add_executable(ctracc-stream-circle stream_circle.cpp)
target_link_libraries(ctracc-stream-circle PRIVATE ctracc::client CLI11::CLI11 ctracc_build_flags)
