# Controller firmware: pure C modules, no I/O, no globals, no allocation (firmware/README.md).
FW_SRC := $(sort $(wildcard firmware/*.c))
$(eval $(call hyq_lib,hyqfw,$(FW_SRC)))


# The controller program and its I/O around ctl (firmware/app/README.md).
include $(TOP)/firmware/app/module.mk
