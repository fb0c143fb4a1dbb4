# ctracc_common: small utilities several modules use, depending on nothing of ctracc
# (docs/ARCHITECTURE.md, "Modules"): the CSV field splitter (header only), the atomic file
# replacement, the text of an errno value, and the joints' feedback and a bus call's status that hal, safety and app share.
ctracc_module(common
  SOURCES atomic_file_write.cpp errno_text.cpp joint_state.cpp
  PUBLIC_DEPS Eigen3::Eigen
  PRIVATE_DEPS fmt::fmt)
