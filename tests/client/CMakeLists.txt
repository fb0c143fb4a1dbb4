# The setpoint stream's client library (docs/STREAMING.md): the wire format, and StreamClient
# against a fake daemon, with the motion of the ctracc-stream-circle example.
ctracc_add_test(test_client_stream_protocol SOURCES stream_protocol_test.cpp LIBS ctracc::client
                LABELS unit)
ctracc_add_test(test_client_stream_client SOURCES stream_client_test.cpp
                LIBS ctracc::client Threads::Threads LABELS unit)
target_include_directories(test_client_stream_client PRIVATE
                           ${PROJECT_SOURCE_DIR}/src/client/examples)

# The pure-Python client (src/client/python), against the same literal bytes and a fake daemon.
if(NOT Python3_EXECUTABLE)
  find_package(Python3 COMPONENTS Interpreter REQUIRED)
endif()
add_test(NAME test_client_python COMMAND ${Python3_EXECUTABLE} -m unittest -v test_ctracc_stream
         WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/python)
set_tests_properties(test_client_python PROPERTIES LABELS "unit;no_sanitizer" TIMEOUT 60
                     ENVIRONMENT "PYTHONPATH=${PROJECT_SOURCE_DIR}/src/client/python")
