# Benchmarks beside the binaries of `make bench` (native tree only):
#  - tools/bench/profile.sh: where a closed-loop tick's time goes (callgrind instruction counts
#    by part, and perf's wall-time split where perf can sample); also `make profile`;
#  - tools/bench/peer_bench.sh: our closed-loop and physics-only real-time factors beside
#    MuJoCo's (pip, venv build/venv-mujoco), interleaved runs, medians, ratios.
# See docs/performance.md.
ifeq ($(ARCH),native)
BENCH_SCRIPTS += $(TOP)/tools/bench/profile.sh $(TOP)/tools/bench/peer_bench.sh
BENCH_DEPS += $(O)/bin/hyq-trial $(O)/bench/bench_sim
endif

.PHONY: profile
profile: $(O)/bin/hyq-trial
	@O=$(O) BIN=$(O)/bin bash $(TOP)/tools/bench/profile.sh
