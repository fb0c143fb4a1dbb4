# ctracc-scope (docs/SCOPE.md): a read-only web view of ctraccd, over its control socket.
ctracc_module(scope
  SOURCES prometheus_text.cpp scope_server.cpp scope_page.cpp
  PUBLIC_DEPS ctracc::app_ctl nlohmann_json::nlohmann_json
  PRIVATE_DEPS fmt::fmt PkgConfig::HTTPLIB Threads::Threads)

add_executable(ctracc-scope ctracc_scope_main.cpp)
target_link_libraries(ctracc-scope PRIVATE ctracc::scope CLI11::CLI11 ctracc_build_flags)
install(TARGETS ctracc-scope RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES ${PROJECT_SOURCE_DIR}/systemd/ctracc-scope.service DESTINATION lib/systemd/system)
