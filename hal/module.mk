# HAL: hal.c picks a backend by URL; each backend lives in its own folder with a module.mk
# that appends its sources to HAL_SRC (hal/sim/, hal/socketcan/, hal/canbus/ for the codec).
# sim_rig/valve_emu/ (the emulated boards) is the robot side of the bus, not part of hyqhal.
HAL_SRC := hal/hal.c
include $(sort $(wildcard $(TOP)/hal/*/module.mk))
$(foreach s,$(HAL_SRC),$(eval $(s)_FLAGS += $(LCM_CFLAGS)))
$(eval $(call hyq_lib,hyqhal,$(HAL_SRC)))
