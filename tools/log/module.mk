# hyq-log (tools/log/README.md): event tail, loss statistics, CSV/MCAP export and Fig. 4 from
# LCM logs, in Python. The LCM types for Python (lcm-gen -p) go to build/python/hyq, with the
# .lcm files beside them (hyq-log reads field types, sizes and comments from those).
# build/bin/hyq-log is a launcher: the venv's Python (mcap, lcm), else the system's.
PY_DIR    := $(TOP)/build/python
PY_STAMP  := $(PY_DIR)/hyq/.stamp
LOG_PYSRC := $(wildcard $(TOP)/tools/log/hyqlog/*.py)

$(PY_STAMP): $(LCM_DEFS) $(TOP)/tools/log/module.mk | $(DEPS_STAMP)
	@echo "  LCMGEN python"
	$(Q)rm -rf $(PY_DIR)/hyq && mkdir -p $(PY_DIR)/hyq/lcm
	$(Q)lcm-gen -p --ppath $(PY_DIR) $(LCM_DEFS)
	$(Q)cp $(LCM_DEFS) $(PY_DIR)/hyq/lcm/
	$(Q)touch $@

$(O)/bin/hyq-log: $(TOP)/tools/log/module.mk $(PY_STAMP) $(VERSION_STAMP)
	@mkdir -p $(@D)
	@echo "  GEN   $@"
	$(Q)printf '%s\n' '#!/bin/sh' \
	  '# hyq-log launcher, written by make (tools/log/module.mk).' \
	  'py="$(TOP)/build/venv/bin/python"; [ -x "$$py" ] || py=/usr/bin/python3' \
	  'export PYTHONPYCACHEPREFIX="$(TOP)/build/pycache"  # no __pycache__ in tools/log' \
	  'export HYQ_LOG_VERSION="$(HYQ_VERSION)"  # hyq-log --version' \
	  'PYTHONPATH="$(PY_DIR):$(TOP)/tools/log$${PYTHONPATH:+:$$PYTHONPATH}" exec "$$py" -m hyqlog "$$@"' \
	  > $@.tmp && chmod +x $@.tmp && mv $@.tmp $@

# The venv (tools/deps.sh makes it) finds the types without PYTHONPATH: build/venv/bin/python
# -c 'from hyq import event_t'. Only once the venv exists (make after tools/deps.sh).
VENV_SITE := $(firstword $(wildcard $(TOP)/build/venv/lib/python3*/site-packages))
ifneq ($(VENV_SITE),)
$(VENV_SITE)/hyq_types.pth: $(TOP)/tools/log/module.mk
	$(Q)echo "$(PY_DIR)" > $@
ifeq ($(ARCH),native)
BIN_TARGETS += $(VENV_SITE)/hyq_types.pth
endif
endif

# Test helper (not a user tool, so not in bin/): counts and drops messages of an LCM log with
# liblcm's own eventlog API, a reader independent of hyq-log's.
tools/log/lcmlog_tool.c_FLAGS := $(LCM_CFLAGS)
$(eval $(call hyq_link,lcmlog-tool,$(O)/tests/helpers/lcmlog-tool,tools/log/lcmlog_tool.c,,$(LCM_LIBS)))

ifeq ($(ARCH),native)
BIN_TARGETS += $(O)/bin/hyq-log $(O)/tests/helpers/lcmlog-tool
INTEG_CHECKS += $(TOP)/tools/log/check-export.sh $(TOP)/tools/log/check-events.sh \
                $(TOP)/tools/log/check-stats.sh $(TOP)/tools/log/check-fig4.sh
endif

.PHONY: log-clean
clean: log-clean
log-clean:
	rm -rf $(PY_DIR) $(TOP)/build/pycache
