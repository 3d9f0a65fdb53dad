# The joint-bus codec and the SocketCAN adapter (docs/can-bus.md). They go into hyqhal (the
# HAL backend needs them), so that anything linking hyqhal links without more; hyqcan
# (sim_rig/valve_emu/module.mk) has them too, for the emulator side.
CANBUS_SRC := hal/canbus/canbus.c hal/canbus/can_sock.c
HAL_SRC += $(CANBUS_SRC)
