# TinyXML 2.6 is the XML parser urdfdom links (Debian's liburdfdom-dev depends on libtinyxml-dev);
# the loader reads the URDF's numbers with it directly (urdf_document.cpp).
pkg_check_modules(TINYXML REQUIRED IMPORTED_TARGET tinyxml)

ctracc_module(model
  SOURCES chain.cpp urdf_loader.cpp urdf_text_file.cpp xml_text_check.cpp urdf_document.cpp
          strict_number.cpp kinematic_tree.cpp rigid_body_merge.cpp joint_poses.cpp
          dynamics_workspace.cpp crba.cpp rnea.cpp forward_dynamics.cpp
  PUBLIC_DEPS Eigen3::Eigen
  PRIVATE_DEPS urdfdom::urdfdom_model PkgConfig::TINYXML fmt::fmt)

# The recursive algorithms are the per-tick hot path: at -O3 gcc inlines Eigen's small fixed-size
# products that it leaves as calls at -O2 (measured with callgrind: docs/BENCHMARKS.md).
ctracc_hot_path_sources(ctracc_model crba.cpp rnea.cpp joint_poses.cpp forward_dynamics.cpp)
