# plaus_: state plausibility (firmware/plaus.c), linked on its own with the robot description.
$(eval $(call hyq_test,test_plaus,tests/fw_plaus/test_plaus.c firmware/plaus.c robot/hyq_model.c,,))
