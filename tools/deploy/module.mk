# Deployment (tools/deploy/README.md): make install (PREFIX, DESTDIR, SYSCONFDIR) and make deb
# (the hyqctl package for amd64 from build/ and for arm64 from build/aarch64/, in build/deb/).
PREFIX     ?= /usr/local
DESTDIR    ?=
SYSCONFDIR ?= $(if $(filter /usr,$(PREFIX)),/etc,$(PREFIX)/etc)
DEB_DIR    := $(TOP)/build/deb
DEB_ARCH   := $(if $(filter aarch64,$(ARCH)),arm64,amd64)

# What install.sh takes from this tree ($(PY_STAMP): hyq-log's types, tools/log/module.mk).
DEPLOY_IN := $(addprefix $(O)/bin/,hyqctl hyq-gait hyq-canmon hyq-canrec can-up) \
             $(O)/lib/libhyqlcm.a $(LCM_LIB) $(PY_STAMP)

.PHONY: install deb deb-tree
install: $(DEPLOY_IN)
	$(Q)$(TOP)/tools/deploy/install.sh --tree $(O) --version "$(HYQ_VERSION)" --prefix "$(PREFIX)" \
	  --sysconfdir "$(SYSCONFDIR)" --destdir "$(DESTDIR)" --run "$(RUN)"

# The package of this tree (the aarch64 one runs its hyqctl under qemu for the config).
deb-tree: $(DEPLOY_IN)
	$(Q)$(TOP)/tools/deploy/deb.sh --tree $(O) --arch $(DEB_ARCH) --version "$(HYQ_VERSION)" \
	  --out $(DEB_DIR) --run "$(RUN)"

# Both packages: the native tree here, the aarch64 tree as make cross builds it; hyq-log view's
# bundle first (tools/log/module.mk: npm, three.js), which both packages carry.
deb: viewer
	$(Q)$(MAKE) --no-print-directory O=$(TOP)/build deb-tree
	$(Q)$(MAKE) --no-print-directory O=$(TOP)/build/aarch64 ARCH=aarch64 deb-tree

# make install, run: the files, the config, a user's C program built with pkg-config hyq-lcm
# and run against memq:// (native, with make test); the .debs (both trees) are checked by
# tools/deploy/check_deb.sh after the aarch64 build (tools/test-all.sh).
ifeq ($(ARCH),native)
INTEG_CHECKS += $(TOP)/tools/deploy/check_install.sh
# hyqctl's systemd readiness and watchdog pings (the unit's Type=notify, WatchdogSec=)
INTEG_CHECKS += $(TOP)/tools/deploy/check_sd_notify.sh
endif

.PHONY: deploy-clean
clean: deploy-clean
deploy-clean:
	rm -rf $(DEB_DIR) $(TOP)/build/deb-stage $(TOP)/build/aarch64/deb-stage
