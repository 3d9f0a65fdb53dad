# hyq-trial: controller + sim rig in lockstep in one process (LCM memq://, HAL sim backend),
# the demo (the paper's experiment with a Fig. 4 plot) and the trials protocol.
TRIAL_SRC := tools/trial/hyq_trial.c tools/trial/trial_opts.c tools/trial/trial_run.c tools/trial/trial_report.c
$(foreach s,$(TRIAL_SRC),$(eval $(s)_FLAGS += $(LCM_CFLAGS)))
$(eval $(call hyq_bin,hyq-trial,$(TRIAL_SRC),hyqsim hyqapp hyqhal hyqfw hyqmodel hyqlcm,$(ODE_LIBS) $(LCM_LIBS)))

# The 3D replay page always (build/demo/index.html: node and npm, tools/deps.sh view); the
# video with VIDEO=1 (build/demo/demo.mp4: chromium and ffmpeg, tools/deps.sh video, ~540 MB,
# and ~1.5 min of rendering: more than the rest of the demo, so only when asked).
demo: $(O)/bin/hyq-trial $(O)/bin/hyq-log viewer $(if $(filter 1,$(VIDEO)),$(TOP)/build/.deps-video)
	@O=$(O) BIN=$(O)/bin VIDEO=$(VIDEO) bash $(TOP)/tools/trial/demo.sh

# SEEDS: a count (5: seeds 1-5, the default), a range (1-20) or a list (1,4,9); tools/trial/tables.py.
trials: $(O)/bin/hyq-trial
	@O=$(O) BIN=$(O)/bin SEEDS="$(SEEDS)" bash $(TOP)/tools/trial/trials.sh

# Beyond the paper: the highest platform stepped up in every run, with and without --adapt.
# SEEDS as for trials; HEIGHTS: platforms in cm (default 4 6 8 10 11 12 13 14).
heights: $(O)/bin/hyq-trial
	@O=$(O) BIN=$(O)/bin SEEDS="$(SEEDS)" HEIGHTS="$(HEIGHTS)" bash $(TOP)/tools/trial/heights.sh

# SEEDS parsing, progress lines, the table and its PNG, on two real trials.
ifeq ($(ARCH),native)
INTEG_CHECKS += $(TOP)/tools/trial/check_tables.sh
endif
