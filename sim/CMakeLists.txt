# The "true" plant of the simulations, and the drive emulation of ctracc-plantd: CiA 402 and MIT
# drives around the plant (sim/plant_drives.cpp).
ctracc_module(sim
  SOURCES friction.cpp disturbance.cpp encoder_model.cpp plant.cpp simulated_joint_bus.cpp
          cia402_drive_emulator.cpp mit_actuator_emulator.cpp plant_drives.cpp plant_drives_peer.cpp
  PUBLIC_DEPS ctracc::model ctracc::hal Eigen3::Eigen
  PRIVATE_DEPS fmt::fmt)
# The plant is integrated on every tick of a simulated run (SimulatedJointBus) and at every SYNC
# of ctracc-plantd.
ctracc_hot_path_sources(ctracc_sim plant.cpp friction.cpp)
