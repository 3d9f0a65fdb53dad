# HAL tests: cmocka units for the sim backend (memq://) and the closed-loop integration checks.
tests/hal/test_hal_sim.c_FLAGS := $(LCM_CFLAGS)
$(eval $(call hyq_test,test_hal_sim,tests/hal/test_hal_sim.c,hyqhal hyqlcm,$(LCM_LIBS)))
