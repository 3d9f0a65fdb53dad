# hyq-gait: the operator's gait command line tool (one hyq_gait_cmd_t on HYQ_GAIT_CMD).
tools/gaitcmd/gaitcmd.c_FLAGS := $(LCM_CFLAGS)
$(eval $(call hyq_bin,hyq-gait,tools/gaitcmd/gaitcmd.c,hyqlcm,$(LCM_LIBS)))
