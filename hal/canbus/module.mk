# The joint-bus codec and the valve-board emulator (docs/can-bus.md).
# The codec and the SocketCAN adapter go into hyqhal (the HAL backend needs them), so that
# anything linking hyqhal links without more. hyqcan adds the emulator for hyq-sim and the
# bus tools: link "hyqcan hyqmodel" (hyqcan before hyqhal if both).
CANBUS_SRC := hal/canbus/canbus.c hal/canbus/can_sock.c
HAL_SRC += $(CANBUS_SRC)
# (sc_url.c: the emulator takes the backend's URL syntax.)
$(eval $(call hyq_lib,hyqcan,$(CANBUS_SRC) hal/canbus/valve_node.c hal/canbus/valve_emu.c \
                            hal/socketcan/sc_url.c))
