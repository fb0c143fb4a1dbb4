# ctracc_hal: the hardware boundary (docs/ARCHITECTURE.md, "Modules"): the JointBus interface, the CAN
# link (hal/can), the drive protocols (hal/protocol) and the SocketCAN joint bus.
set(CTRACC_HAL_SOURCES
  bus_load.cpp
  bus_plan.cpp
  cia402_channel.cpp
  drive_fault.cpp
  joint_bus.cpp
  mit_channel.cpp
  socketcan_bus.cpp
  can/error_frame.cpp
  can/interface_info.cpp
  can/memory_transport.cpp
  can/socketcan_transport.cpp
  protocol/cia402_drive.cpp
  protocol/cia402_objects.cpp
  protocol/cia402_state.cpp
  protocol/decode_status.cpp
  protocol/emcy.cpp
  protocol/emcy_text.cpp
  protocol/joint_units.cpp
  protocol/mit.cpp
  protocol/nmt.cpp
  protocol/pdo.cpp
  protocol/sdo.cpp
  protocol/sdo_transfer.cpp
  protocol/sync.cpp)

ctracc_module(hal
  SOURCES ${CTRACC_HAL_SOURCES}
  PUBLIC_DEPS ctracc::common Eigen3::Eigen
  PRIVATE_DEPS PkgConfig::SOCKETCAN)
