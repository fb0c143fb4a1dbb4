# ctracc_common: small utilities several modules use, depending on nothing of ctracc
# (docs/ARCHITECTURE.md, "Modules"): the CSV field splitter (header only) and the atomic file
# replacement.
ctracc_module(common
  SOURCES atomic_file_write.cpp
  PRIVATE_DEPS fmt::fmt)
