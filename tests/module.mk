# Tests that belong to no single module. Module tests live in tests/<module>/ with their own
# module.mk fragment included from here.
include $(sort $(wildcard $(TOP)/tests/*/module.mk))

# The dependency rules of docs/architecture.md over every #include (tools/include_rules.py),
# with the checker's own wrong-way cases; about 2 s of CPU.
INTEG_CHECKS += $(TOP)/tests/check_includes.sh
# -h/--help/--version on every program in bin/, one interface-list syntax, no helper in bin/.
INTEG_CHECKS += $(TOP)/tests/check_cli.sh

tests/test_lcm_types.c_FLAGS := $(LCM_CFLAGS)
$(eval $(call hyq_test,test_lcm_types,tests/test_lcm_types.c,hyqlcm,$(LCM_LIBS)))
