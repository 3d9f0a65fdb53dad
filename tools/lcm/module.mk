# The project's liblcm (tools/lcm/README.md): Debian's LCM 1.3.1 source with tools/lcm/patches,
# static, built by build-lcm.sh into $(LCM_DIR) (LCM_DIR, LCM_LIB, LCM_CFLAGS, LCM_LIBS are set
# in the top Makefile). The script keeps a stamp: a rerun with the same inputs returns at once.
LCM_PATCHES := $(TOP)/tools/lcm/patches/series $(wildcard $(TOP)/tools/lcm/patches/*.patch)
$(LCM_LIB): $(TOP)/tools/lcm/build-lcm.sh $(LCM_PATCHES) | $(DEPS_STAMP)
	$(Q)CC="$(CC)" AR="$(AR)" SYSROOT="$(SYSROOT)" $(TOP)/tools/lcm/build-lcm.sh $(ARCH) $(LCM_DIR)
# Built before any source is compiled (every object waits for lcm-types, i.e. this stamp) ...
$(LCM_STAMP): | $(LCM_LIB)
# ... and a rebuilt library relinks every LCM program (each links hyqlcm).
$(call objs,$(LCM_CSRC)): $(LCM_LIB)

# hyq-lcm-fuzz: hostile LCM datagrams (the probes of issue 13 and a random/structured fuzz).
tools/lcm/lcm_fuzz.c_FLAGS := $(LCM_CFLAGS)
$(eval $(call hyq_bin,hyq-lcm-fuzz,tools/lcm/lcm_fuzz.c,hyqlcm,$(LCM_LIBS)))

# The 10^6-datagram run against hyqctl + hyq-sim (tests/lcm/check_lcm_fuzz.sh does 10^5 in
# make test). FUZZ_COUNT, FUZZ_RATE, FUZZ_SEED override.
.PHONY: fuzz-lcm
fuzz-lcm: all
	$(Q)O=$(O) BIN=$(O)/bin FUZZ_COUNT=$${FUZZ_COUNT:-1000000} $(TOP)/tests/lcm/check_lcm_fuzz.sh
