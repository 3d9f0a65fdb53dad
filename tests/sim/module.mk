# Simulation rig tests: cmocka units (test_sim), the hyq-sim LCM check, the benchmark.
tests/sim/test_sim.c_FLAGS := $(LCM_CFLAGS)
$(eval $(call hyq_test,test_sim,tests/sim/test_sim.c,hyqsim hyqfw,$(ODE_LIBS)))
