# The Debian package (scripts/package, cmake/CtraccPackage.cmake). Label `package`: run after
# scripts/package has built the .deb (scripts/test does), by `ctest -L package`; the install
# test needs root and overlayfs and is skipped (exit 77) without them or without the .deb.
add_test(NAME package_install_upgrade_remove
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install_upgrade_remove.sh
                 ${PROJECT_BINARY_DIR}/package/ctracc_${PROJECT_VERSION}_amd64.deb)
set_tests_properties(package_install_upgrade_remove PROPERTIES
  LABELS "package;no_sanitizer" SKIP_RETURN_CODE 77 TIMEOUT 300 RUN_SERIAL TRUE)
# The bash completion against the programs' own --help (no package needed).
add_test(NAME package_bash_completion
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/completion_test.sh
                 $<TARGET_FILE_DIR:ctraccd> $<TARGET_FILE_DIR:ctracc-scope>)
set_tests_properties(package_bash_completion PROPERTIES LABELS "unit;no_sanitizer" TIMEOUT 60)
