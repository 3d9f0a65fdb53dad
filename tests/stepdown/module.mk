# Unit tests of stepdown_ (firmware/stepdown.h): the reach past the nominal touchdown through
# its swing-modifier hooks. Links the module alone.
$(eval $(call hyq_test,test_stepdown,tests/stepdown/test_stepdown.c firmware/stepdown.c firmware/ctl_event.c robot/hyq_model.c,,))
