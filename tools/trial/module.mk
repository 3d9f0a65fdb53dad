# hyq-trial: controller + sim rig in lockstep in one process (LCM memq://, HAL sim backend),
# the demo (the paper's experiment with a Fig. 4 plot) and the trials protocol.
TRIAL_SRC := tools/trial/hyq_trial.c tools/trial/grade.c
$(foreach s,$(TRIAL_SRC),$(eval $(s)_FLAGS += $(LCM_CFLAGS)))
$(eval $(call hyq_bin,hyq-trial,$(TRIAL_SRC),hyqsim hyqapp hyqhal hyqfw hyqmodel hyqlcm,$(ODE_LIBS) $(LCM_LIBS)))

demo: $(O)/bin/hyq-trial $(O)/bin/hyq-log
	@O=$(O) BIN=$(O)/bin bash $(TOP)/tools/trial/demo.sh

trials: $(O)/bin/hyq-trial
	@O=$(O) BIN=$(O)/bin bash $(TOP)/tools/trial/trials.sh

# Beyond the paper: the highest platform stepped up N/N, with and without --adapt.
heights: $(O)/bin/hyq-trial
	@O=$(O) BIN=$(O)/bin bash $(TOP)/tools/trial/heights.sh
