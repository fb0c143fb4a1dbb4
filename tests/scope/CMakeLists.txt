# ctracc-scope's Prometheus text, against literal lines of the format.
ctracc_add_test(test_scope_prometheus_text SOURCES prometheus_text_test.cpp LIBS ctracc::scope
                LABELS unit)
# Its unit, by systemd-analyze.
ctracc_add_test(test_scope_systemd SOURCES scope_systemd_test.cpp LABELS unit)
add_dependencies(test_scope_systemd ctracc-scope)
