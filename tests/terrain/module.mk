# Unit tests of terrain_ (firmware/terrain.h): odometry, foothold elevations, step and face,
# stall, body height. Links the module's source alone.
$(eval $(call hyq_test,test_terrain,tests/terrain/test_terrain.c firmware/terrain.c firmware/ctl_event.c robot/hyq_model.c,,))
