# The valve-board emulator (sim_rig/valve_emu/valve_emu.h): the robot's side of the joint bus,
# for hyq-sim --bus, valve-emu and the HIL checks. Not part of the HAL: no HAL source includes
# it. Beside the sim rig, which poses as the robot; unlike the rig, pure C without ODE or LCM.
# Library hyqcan: the codec and adapter, the emulated boards, and the backend's URL parser
# (sc_url.c: the emulator takes the same URL as the controller). Link "hyqcan hyqmodel"
# (hyqcan before hyqhal if both).
$(eval $(call hyq_lib,hyqcan,$(CANBUS_SRC) sim_rig/valve_emu/valve_node.c \
                            sim_rig/valve_emu/valve_emu.c hal/socketcan/sc_url.c))
