# The docs against the programs: every command line README.md and docs/*.md write out names only
# subcommands and options the program's --help lists (doc_commands_test.py).
add_test(NAME docs_command_lines
         COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/doc_commands_test.py ${PROJECT_SOURCE_DIR}
                 $<TARGET_FILE_DIR:ctraccd> $<TARGET_FILE_DIR:ctracc-scope>)
set_tests_properties(docs_command_lines PROPERTIES LABELS "unit;no_sanitizer" TIMEOUT 120)
