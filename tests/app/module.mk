# The controller's I/O side (firmware/app/): the control loop on a scripted HAL and memq://.
tests/app/test_loop.c_FLAGS := $(LCM_CFLAGS)
$(eval $(call hyq_test,test_loop,tests/app/test_loop.c,hyqapp hyqhal hyqfw hyqmodel hyqlcm,$(LCM_LIBS)))
