# LCM hardening (issue 13): the URL check (unit), a bare subscriber built against both the
# project's liblcm and Debian's, the probe check and the fuzz check (tools/lcm/README.md).
$(eval $(call hyq_test,test_lcm_url,tests/lcm/test_lcm_url.c,hyqlcm,))
$(eval $(call hyq_test,test_lcm_limits,tests/lcm/test_lcm_limits.c,hyqlcm,$(LCM_LIBS)))
# memq:// (patch 0005): order, content, no allocation once warm (liblcm's allocator calls
# counted through --wrap: the library is static). hyqlcm: relinked when liblcm.a is rebuilt.
tests/lcm/test_lcm_memq.c_FLAGS := $(LCM_CFLAGS)
$(eval $(call hyq_test,test_lcm_memq,tests/lcm/test_lcm_memq.c tests/common/alloc_count.c,hyqlcm,$(LCM_LIBS) $(ALLOC_WRAP)))
tests/lcm/test_lcm_hardening.c_FLAGS := $(LCM_CFLAGS)
$(eval $(call hyq_test,test_lcm_hardening,tests/lcm/test_lcm_hardening.c,hyqlcm,$(LCM_LIBS)))

tests/lcm/lcm_rx.c_FLAGS := $(LCM_CFLAGS)
$(eval $(call hyq_helper,hyq-lcm-rx,tests/lcm/lcm_rx.c,,$(LCM_LIBS)))

ifeq ($(ARCH),native)
# The same object against Debian's unpatched liblcm.so.1 (the headers are the same), to show
# the probes crash it: the check reports that run and never fails on it.
# Without Debian's liblcm-dev it is not built and the check says so.
ifneq ($(LCM_DEBIAN_LIBS),)
BIN_TARGETS += $(O)/tests/helpers/hyq-lcm-rx-debian
$(O)/tests/helpers/hyq-lcm-rx-debian: $(call objs,tests/lcm/lcm_rx.c)
	@mkdir -p $(@D)
	@echo "  LD    $@"
	$(Q)rm -f $(O)/bin/$(@F) && $(CXX) $(LDFLAGS) -o $@ $^ $(LCM_DEBIAN_LIBS) -lm
endif

INTEG_CHECKS += $(TOP)/tests/lcm/check_lcm_probes.sh $(TOP)/tests/lcm/check_lcm_fuzz.sh \
                $(TOP)/tests/lcm/check_lcm_url_refused.sh
endif
