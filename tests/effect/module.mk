# Unit tests of effect_ (firmware/effect.h): the commands-take-effect monitor's two rules.
$(eval $(call hyq_test,test_effect,tests/effect/test_effect.c firmware/effect.c,,))
