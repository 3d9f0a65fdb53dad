# Tests that belong to no single module. Module tests live in tests/<module>/ with their own
# module.mk fragment included from here.
include $(sort $(wildcard $(TOP)/tests/*/module.mk))

tests/test_lcm_types.c_FLAGS := $(LCM_CFLAGS)
$(eval $(call hyq_test,test_lcm_types,tests/test_lcm_types.c,hyqlcm,$(LCM_LIBS)))
