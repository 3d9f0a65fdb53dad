# Joint-bus tests (docs/can-bus.md): cmocka units, the fuzz check, and HIL checks on vcan
# (inside User-mode Linux when this kernel has no SocketCAN: tools/can/uml-run.sh).
$(eval $(call hyq_test,test_canbus,tests/can/test_canbus.c,,))
$(eval $(call hyq_test,test_canbus_node,tests/can/test_canbus_node.c,hyqhal hyqcan,))
INTEG_CHECKS += $(TOP)/tests/can/check_fuzz.sh
# The DBC (tools/can/dbc_gen.py writes it): attributes and comments, and a cantools-encoded log
# decoded by the C codec, without a bus.
INTEG_CHECKS += $(TOP)/tests/can/check_dbc.sh
INTEG_CHECKS += $(TOP)/tests/can/check_hil_lockstep.sh
INTEG_CHECKS += $(TOP)/tests/can/check_hil_watchdog.sh
INTEG_CHECKS += $(TOP)/tests/can/check_hil_lostnode.sh
INTEG_CHECKS += $(TOP)/tests/can/check_hil_flood.sh
INTEG_CHECKS += $(TOP)/tests/can/check_hil_busoff.sh
INTEG_CHECKS += $(TOP)/tests/can/check_hil_trot.sh
# CAN faults of issue 13 (docs/reliability.md): the boards' default command watchdog (stop,
# stale, hang), error-passive, transmit errors (ENOBUFS), an interface down mid-run, a frozen
# board under hyqctl (probe 10).
INTEG_CHECKS += $(TOP)/tests/can/check_hil_cmdwd.sh
INTEG_CHECKS += $(TOP)/tests/can/check_hil_passive.sh
INTEG_CHECKS += $(TOP)/tests/can/check_hil_txerr.sh
INTEG_CHECKS += $(TOP)/tests/can/check_hil_ifdown.sh
INTEG_CHECKS += $(TOP)/tests/can/check_hil_frozen.sh
# The SocketCAN backend's events and counters through the HAL, without a bus (intrusive).
tests/can/test_sc_events.c_FLAGS := $(LCM_CFLAGS)
$(eval $(call hyq_test,test_sc_events,tests/can/test_sc_events.c,hyqhal hyqmodel hyqlcm,$(LCM_LIBS)))
