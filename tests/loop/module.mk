# Closed-loop tests: cmocka tests of ctl_ (config, operator commands, determinism, safe state)
# and integration checks that run hyq-trial (flat trot, 8 cm and 11 cm step-ups, fixed seeds).
$(eval $(call hyq_test,test_ctl,tests/loop/test_ctl.c,hyqfw,))
