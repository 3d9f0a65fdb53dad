# make spy (lcm-spy with our types) and the check that the jar decodes what we publish.
SPY_CHECK_CLASS := $(TOP)/build/java/check/SpyDecodeCheck.class

tools/spy/lcm-samples.c_FLAGS := $(LCM_CFLAGS)
$(eval $(call hyq_helper,lcm-samples,tools/spy/lcm-samples.c,hyqlcm,$(LCM_LIBS)))

$(SPY_CHECK_CLASS): $(TOP)/tools/spy/SpyDecodeCheck.java | $(DEPS_STAMP)
	@mkdir -p $(@D)
	$(Q)javac -nowarn -d $(@D) -cp /usr/share/java/lcm.jar $<
ifeq ($(ARCH),native)
JAVA_TARGETS += $(SPY_CHECK_CLASS)
INTEG_CHECKS += $(TOP)/tools/spy/check_jar_decode.sh $(TOP)/tools/spy/check_spy_starts.sh
endif

spy: $(LCM_JAR)
	$(Q)$(TOP)/tools/spy/spy.sh $(LCM_URL)
