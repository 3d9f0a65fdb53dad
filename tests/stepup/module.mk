# Unit tests of stepup_ (firmware/stepup.h): transition gait, high swings, step-up swings,
# ellipse origins. Links the module (and terrain_'s below(), which it reads) alone.
$(eval $(call hyq_test,test_stepup,tests/stepup/test_stepup.c firmware/stepup.c firmware/terrain.c firmware/ctl_event.c robot/hyq_model.c,,))
