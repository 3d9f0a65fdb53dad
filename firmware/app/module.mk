# The controller's I/O side: library hyqapp (the control loop, and ctl status, events and gait
# commands to and from LCM, the config file), shared by hyqctl and hyq-trial; hyqctl, the program.
APP_SRC := firmware/app/conf_file.c firmware/app/ctl_msg.c firmware/app/loop.c \
           firmware/app/sd_notify.c
$(foreach s,$(APP_SRC) firmware/app/hyqctl.c,$(eval $(s)_FLAGS += $(LCM_CFLAGS)))
$(eval $(call hyq_lib,hyqapp,$(APP_SRC)))
$(eval $(call hyq_bin,hyqctl,firmware/app/hyqctl.c,hyqapp hyqhal hyqfw hyqmodel hyqlcm,$(LCM_LIBS)))
