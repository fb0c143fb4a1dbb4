ctracc_add_test(test_model_two_link_closed_form SOURCES two_link_closed_form_test.cpp
                LIBS ctracc::model LABELS unit)
ctracc_add_test(test_model_urdf_errors SOURCES urdf_errors_test.cpp LIBS ctracc::model LABELS unit)
ctracc_add_test(test_model_properties SOURCES dynamics_properties_test.cpp random_chain_urdf.cpp
                LIBS ctracc::model LABELS unit)

# KDL (and kdl_parser) are test-only oracles.
add_library(ctracc_kdl_oracle STATIC kdl_oracle.cpp random_chain_urdf.cpp)
target_include_directories(ctracc_kdl_oracle PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ctracc_kdl_oracle PUBLIC Eigen3::Eigen PRIVATE PkgConfig::KDL_ORACLE
                      ${KDL_PARSER_LIBRARY} ctracc_build_flags)
ctracc_add_test(test_model_vs_kdl SOURCES dynamics_vs_kdl_test.cpp
                LIBS ctracc::model ctracc_kdl_oracle LABELS unit)
ctracc_add_test(test_model_urdf_tree SOURCES urdf_tree_test.cpp LIBS ctracc::model LABELS unit)
ctracc_add_test(test_model_urdf_text SOURCES urdf_text_test.cpp LIBS ctracc::model LABELS unit)
ctracc_add_test(test_model_urdf_numbers SOURCES urdf_numbers_test.cpp LIBS ctracc::model LABELS unit)
ctracc_add_test(test_model_urdf_file SOURCES urdf_file_test.cpp LIBS ctracc::model LABELS unit)
ctracc_add_test(test_model_urdf_fuzz SOURCES urdf_fuzz_test.cpp LIBS ctracc::model LABELS unit)
