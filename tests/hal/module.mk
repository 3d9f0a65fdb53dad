# HAL tests: cmocka units for the sim backend (memq://) and the mem backend, and the closed-loop integration checks.
tests/hal/test_hal_sim.c_FLAGS := $(LCM_CFLAGS)
$(eval $(call hyq_test,test_hal_sim,tests/hal/test_hal_sim.c,hyqhal hyqmodel hyqlcm,$(LCM_LIBS)))
# The mem backend (in-process mailbox: hyq-trial without a log).
tests/hal/test_hal_mem.c_FLAGS := $(LCM_CFLAGS)
$(eval $(call hyq_test,test_hal_mem,tests/hal/test_hal_mem.c,hyqhal hyqmodel hyqlcm,$(LCM_LIBS)))

# hyq-lcm-probe: listener (and fake lockstep robot) for the checks below; a test helper.
tests/hal/lcm_probe.c_FLAGS := $(LCM_CFLAGS)
$(eval $(call hyq_helper,hyq-lcm-probe,tests/hal/lcm_probe.c,hyqmodel hyqlcm,$(LCM_LIBS)))

# Closed-loop checks over LCM on loopback (each on a multicast port of its own run).
INTEG_CHECKS += $(TOP)/tests/hal/check_sim_trot.sh $(TOP)/tests/hal/check_gait_refused.sh \
                $(TOP)/tests/hal/check_sigterm_safe.sh $(TOP)/tests/hal/check_stream_lost.sh \
                $(TOP)/tests/hal/check_lcm_split.sh $(TOP)/tests/hal/check_malformed.sh \
                $(TOP)/tests/hal/check_hostile.sh

# hyq-lcm-attack: well-formed hostile LCM traffic (floods, forged streams, absurd commands) for
# check_hostile.sh; a test helper, not a user tool.
tests/hal/lcm_attack.c_FLAGS := $(LCM_CFLAGS)
$(eval $(call hyq_helper,hyq-lcm-attack,tests/hal/lcm_attack.c,hyqlcm,$(LCM_LIBS)))
