# Simulation rig: HyQ in ODE (library hyqsim, C API in sim_rig/sim.h and sim_rig/grade.h) and
# hyq-sim, the LCM server. See sim_rig/README.md. The emulated valve boards (library hyqcan):
# sim_rig/valve_emu/module.mk.
include $(TOP)/sim_rig/valve_emu/module.mk
# In the aarch64 tree pkg-config names the sysroot's include folder with -I, so the warnings
# of LCM's own headers (lcm_coretypes.h: casts away const, size_t to int) would fail -Werror;
# -isystem on the same folder makes it a system folder again, as /usr/include is natively.
ifeq ($(ARCH),aarch64)
SIM_SYS_CFLAGS := -isystem $(SYSROOT)/usr/include
else
SIM_SYS_CFLAGS :=
endif
SIM_SRC := sim_rig/sim.cc sim_rig/grade.cc sim_rig/sim_opts.c sim_rig/jw.c sim_rig/event_grade.c
sim_rig/sim.cc_FLAGS := $(ODE_CFLAGS) $(EIGEN_CFLAGS) $(LCM_CFLAGS) $(SIM_SYS_CFLAGS)
sim_rig/grade.cc_FLAGS := $(LCM_CFLAGS) $(SIM_SYS_CFLAGS)
sim_rig/sim_opts.c_FLAGS := $(LCM_CFLAGS) $(SIM_SYS_CFLAGS)
sim_rig/event_grade.c_FLAGS := $(LCM_CFLAGS) $(SIM_SYS_CFLAGS)
$(eval $(call hyq_lib,hyqsim,$(SIM_SRC)))

sim_rig/hyq_sim_main.cc_FLAGS := $(LCM_CFLAGS) $(SIM_SYS_CFLAGS)
$(eval $(call hyq_bin,hyq-sim,sim_rig/hyq_sim_main.cc,hyqsim hyqcan hyqmodel hyqlcm,$(ODE_LIBS) $(LCM_LIBS)))
