# Joint-bus tools (docs/can-bus.md): the valve-board emulator with a toy model, the bus
# monitor, and the HAL driver the HIL checks use. Scripts: can-up.sh (real interfaces),
# uml-run.sh (vcan inside User-mode Linux when this kernel has none).
$(eval $(call hyq_bin,valve-emu,tools/can/valve_emu_main.c,hyqcan hyqmodel,))
$(eval $(call hyq_bin,hyq-canmon,tools/can/canmon.c,hyqcan hyqmodel,))
tools/can/can_hal_loop.c_FLAGS := $(LCM_CFLAGS)
$(eval $(call hyq_bin,hyq-canhal,tools/can/can_hal_loop.c,hyqhal hyqmodel hyqlcm,$(LCM_LIBS)))
# candump -L format recorder that batches (recvmmsg): the HIL trot's log at a fraction of
# candump's cost under User-mode Linux.
$(eval $(call hyq_bin,hyq-canrec,tools/can/canrec.c,,))
