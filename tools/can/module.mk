# Joint-bus tools (docs/can-bus.md): the valve-board emulator with a toy model, the bus
# monitor, and the faulty controller of the HIL checks (hyq-canfault, a test helper: hyqctl's
# loop with a fault in the HAL's write; every other HIL run is hyqctl itself). Scripts: can-up.sh (real
# interfaces; make writes it as $(O)/bin/can-up with the version), uml-run.sh (vcan inside
# User-mode Linux when this kernel has none). Interface lists: tools/can/iflist.h.
$(eval $(call hyq_bin,valve-emu,tools/can/valve_emu_main.c tools/can/iflist.c,hyqcan hyqmodel,))
$(eval $(call hyq_bin,hyq-canmon,tools/can/canmon.c tools/can/iflist.c,hyqcan hyqmodel,))
tools/can/can_fault.c_FLAGS := $(LCM_CFLAGS)
$(eval $(call hyq_helper,hyq-canfault,tools/can/can_fault.c,hyqapp hyqhal hyqfw hyqmodel hyqlcm,$(LCM_LIBS)))
# candump -L format recorder that batches (recvmmsg): the HIL trot's log at a fraction of
# candump's cost under User-mode Linux.
$(eval $(call hyq_bin,hyq-canrec,tools/can/canrec.c tools/can/iflist.c,,))

# can-up: the script with its version filled in, beside the programs (and in the .deb).
BIN_TARGETS += $(O)/bin/can-up
$(O)/bin/can-up: $(TOP)/tools/can/can-up.sh $(VERSION_STAMP)
	@mkdir -p $(@D)
	@echo "  GEN   $@"
	$(Q)sed 's/@HYQ_VERSION@/$(HYQ_VERSION)/' $< >$@.tmp && chmod +x $@.tmp && mv $@.tmp $@
