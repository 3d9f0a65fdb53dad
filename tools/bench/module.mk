# Benchmarks beside the binaries of `make bench` (native tree only):
#  - tools/bench/profile.sh: where a closed-loop tick's time goes (callgrind instruction counts
#    by part, and perf's wall-time split where perf can sample); also `make profile`;
#  - tools/bench/peer_bench.sh: our closed-loop and physics-only real-time factors beside
#    MuJoCo's (pip, venv build/venv-mujoco), interleaved runs, medians, ratios;
#  - tools/bench/stop_flood.sh: a stop during a gait-command flood, 10 times (docs/reliability.md);
#  - tools/bench/rt_load.sh: realtime trots and SIGKILLs of hyq-sim under stress-ng (the same).
# See docs/performance.md.
ifeq ($(ARCH),native)
BENCH_SCRIPTS += $(TOP)/tools/bench/profile.sh $(TOP)/tools/bench/peer_bench.sh \
                 $(TOP)/tools/bench/stop_flood.sh $(TOP)/tools/bench/rt_load.sh
BENCH_DEPS += $(O)/bin/hyq-trial $(O)/bench/bench_sim $(O)/bin/hyqctl $(O)/bin/hyq-sim \
              $(O)/bin/hyq-gait $(O)/tests/helpers/hyq-lcm-attack $(O)/tests/helpers/hyq-lcm-probe
endif

.PHONY: profile
profile: $(O)/bin/hyq-trial
	@O=$(O) BIN=$(O)/bin bash $(TOP)/tools/bench/profile.sh

# The ODE settings evaluation (tools/bench/ode_eval.py, `make ode-eval`): hyq-trial and bench_sim
# (sources named here: tools/trial/module.mk is read after this file)
# as they are, linked with a shim that takes the ODE fields of the sim config from HYQ_ODE_OPTS
# and reports the hinge error (tools/bench/ode_opts.c).
ODE_WRAP := $(call wrap,hyq_sim_config_default hyq_sim_step hyq_sim_destroy)
$(eval $(call hyq_link,hyq-trial-odeopts,$(O)/bench/hyq-trial-odeopts,tools/trial/hyq_trial.c tools/trial/trial_opts.c tools/trial/trial_run.c tools/trial/trial_report.c tools/bench/ode_opts.c,hyqsim hyqapp hyqhal hyqfw hyqmodel hyqlcm,$(ODE_LIBS) $(LCM_LIBS) $(ODE_WRAP)))
$(eval $(call hyq_link,bench_sim-odeopts,$(O)/bench/bench_sim-odeopts,tests/sim/bench_sim.c robot/hyq_model.c robot/hyq_urdf.c tools/bench/ode_opts.c,hyqsim,$(ODE_LIBS) $(ODE_WRAP)))
# In $(O)/bench, not $(O)/bin: they are measuring tools, not programs (check_cli checks bin/).
ODE_EVAL_BINS := $(O)/bench/hyq-trial-odeopts $(O)/bench/bench_sim-odeopts

.PHONY: ode-eval
ode-eval: $(ODE_EVAL_BINS)
	@O=$(O) BIN=$(O)/bench /usr/bin/python3 $(TOP)/tools/bench/ode_eval.py

# What hyq-trial --stop-settled changes: the committed campaigns again with it, every verdict
# against the stored whole-run results (tools/bench/settled_eval.py; SETTLED_S, SETTLED_CAMPAIGNS).
.PHONY: settled-eval
settled-eval: $(O)/bin/hyq-trial $(O)/bin/hyq-campaign
	@BIN=$(O)/bin OUT=$(O)/settled-eval /usr/bin/python3 $(TOP)/tools/bench/settled_eval.py
