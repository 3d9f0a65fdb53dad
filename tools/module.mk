# Tools: each in its own folder with a module.mk.
include $(sort $(wildcard $(TOP)/tools/*/module.mk))
