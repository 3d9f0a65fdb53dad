# Simulation rig tests: cmocka units (test_sim), the hyq-sim LCM check, the benchmark.
# robot/hyq_model.c (joint names, ranges, standing pose) is compiled in directly rather than
# linking all of hyqfw: the rig needs nothing else from the firmware.
tests/sim/test_sim.c_FLAGS := $(LCM_CFLAGS) $(SIM_SYS_CFLAGS)
$(eval $(call hyq_test,test_sim,tests/sim/test_sim.c robot/hyq_model.c robot/hyq_urdf.c,hyqsim,$(ODE_LIBS)))
# The option tables of hyq-sim and hyq-trial (sim_rig/sim_opts.h).
tests/sim/test_sim_opts.c_FLAGS := $(LCM_CFLAGS) $(SIM_SYS_CFLAGS)
$(eval $(call hyq_test,test_sim_opts,tests/sim/test_sim_opts.c robot/hyq_model.c robot/hyq_urdf.c,hyqsim,$(ODE_LIBS)))
# The truth grader's definitions (sim_rig/event_grade.h).
tests/sim/test_event_grade.c_FLAGS := $(LCM_CFLAGS) $(SIM_SYS_CFLAGS)
$(eval $(call hyq_test,test_event_grade,tests/sim/test_event_grade.c robot/hyq_model.c robot/hyq_urdf.c,hyqsim,$(ODE_LIBS)))

# A tiny PD controller over LCM, for the hyq-sim checks (a test helper).
tests/sim/sim_pd_client.c_FLAGS := $(LCM_CFLAGS) $(SIM_SYS_CFLAGS)
$(eval $(call hyq_helper,hyq-sim-pdclient,tests/sim/sim_pd_client.c robot/hyq_model.c,hyqlcm,$(LCM_LIBS)))
INTEG_CHECKS += $(TOP)/tests/sim/check_hyq_sim_lcm.sh
# The physical domain's options in hyq-sim and hyq-trial: tables, refusals, JSON, effects.
INTEG_CHECKS += $(TOP)/tests/sim/check_domain_opts.sh

# Benchmark: wall time per simulated second while stepping in place.
tests/sim/bench_sim.c_FLAGS := $(SIM_SYS_CFLAGS)
$(eval $(call hyq_bench,bench_sim,tests/sim/bench_sim.c robot/hyq_model.c robot/hyq_urdf.c,hyqsim,$(ODE_LIBS)))
INTEG_CHECKS += $(TOP)/tests/sim/check_urdf_table.sh
