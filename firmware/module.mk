# Controller firmware: pure C modules, no I/O, no globals, no allocation (firmware/README.md).
FW_SRC := $(sort $(wildcard firmware/*.c))
$(eval $(call hyq_lib,hyqfw,$(FW_SRC)))

firmware/app/hyqctl.c_FLAGS := $(LCM_CFLAGS)
$(eval $(call hyq_bin,hyqctl,firmware/app/hyqctl.c,hyqhal hyqfw hyqmodel hyqlcm,$(LCM_LIBS)))
