# LCM message types: one .lcm per type. C goes to build/gen/lcm (compiled into libhyqlcm.a),
# Java to build/java/hyq_types.jar (for lcm-spy). Generated code never enters git.

LCM_DEFS  := $(sort $(wildcard $(TOP)/lcm_types/*.lcm))
LCM_NAMES := $(basename $(notdir $(LCM_DEFS)))
LCM_CSRC  := $(foreach n,$(LCM_NAMES),$(GEN)/lcm/hyq_$(n).c)
LCM_JAR   := $(TOP)/build/java/hyq_types.jar
LCM_STAMP := $(GEN)/lcm/.stamp

lcm-types: $(LCM_STAMP)
$(LCM_CSRC): $(LCM_STAMP)
$(LCM_STAMP): $(LCM_DEFS) $(TOP)/lcm_types/module.mk | $(DEPS_STAMP)
	@mkdir -p $(GEN)/lcm
	@echo "  LCMGEN $(words $(LCM_DEFS)) types"
	$(Q)rm -f $(GEN)/lcm/hyq_*.[ch]
	$(Q)lcm-gen -c --c-cpath $(GEN)/lcm --c-hpath $(GEN)/lcm $(LCM_DEFS)
	$(Q)touch $@

# hyq_msg.c: the HAL's I/O types to and from their messages (lcm_types/hyq_msg.h), beside the
# types, so that the sim rig and the controller side share it without depending on each other.
# hyq_lcm_url.c: the one check of LCM URLs (no liblcm calls), with the types every LCM user links.
lcm_types/hyq_msg.c_FLAGS := $(LCM_CFLAGS)
$(eval $(call hyq_lib,hyqlcm,$(LCM_CSRC) lcm_types/hyq_msg.c lcm_types/hyq_lcm_url.c))

# The Java types jar, for lcm-spy and the decode check.
$(LCM_JAR): $(LCM_DEFS) | $(DEPS_STAMP)
	@echo "  JAR   $@"
	$(Q)rm -rf $(GEN)/java && mkdir -p $(GEN)/java/src $(GEN)/java/classes $(@D)
	$(Q)lcm-gen -j --jpath $(GEN)/java/src $(LCM_DEFS)
	$(Q)javac -nowarn -d $(GEN)/java/classes -cp /usr/share/java/lcm.jar \
	      $$(find $(GEN)/java/src -name '*.java')
	$(Q)jar cf $@ -C $(GEN)/java/classes .
# Java is the spy profile's (tools/deps.sh spy): built for make spy and the integration checks,
# not by a plain make.
JAVA_TARGETS += $(LCM_JAR)
