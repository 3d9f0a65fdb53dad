# Closed-loop tests: cmocka tests of ctl_ (config, operator commands, determinism, safe state)
# and integration checks that run hyq-trial (flat trot, 8 cm and 11 cm step-ups, fixed seeds).
$(eval $(call hyq_test,test_ctl,tests/loop/test_ctl.c tests/common/stand.c,hyqfw hyqmodel,))
# ctl_ against absurd, frozen and fuzzed states (sanitizers catch any undefined behaviour).
$(eval $(call hyq_test,test_ctl_hostile,tests/loop/test_ctl_hostile.c tests/common/stand.c,hyqfw hyqmodel,))

# hyq_bench: ctl_step timing (all legs in swing, reflexes running) and no allocation in the tick.
$(eval $(call hyq_bench,hyq_bench,tests/loop/bench_ctl.c tests/common/alloc_count.c,hyqfw hyqmodel,$(ALLOC_WRAP)))

INTEG_CHECKS += $(TOP)/tests/loop/check_conf.sh $(TOP)/tests/loop/check_trial_options.sh $(TOP)/tests/loop/check_flat.sh \
                $(TOP)/tests/loop/check_step8.sh $(TOP)/tests/loop/check_step11.sh \
                $(TOP)/tests/loop/check_reflex_matters.sh
# Reflexes against the simulator's truth (issue 22): fixed seeds with every trigger true, every
# impact answered, the walk-on; a slide answered, and missed without the slide rule.
INTEG_CHECKS += $(TOP)/tests/loop/check_truth.sh
