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

$(O)/bin/hyq-log: $(TOP)/tools/log/module.mk $(PY_STAMP) $(VERSION_STAMP) $(O)/bin/hyq-grade
	@mkdir -p $(@D)
	@echo "  GEN   $@"
	$(Q)printf '%s\n' '#!/bin/sh' \
	  '# hyq-log launcher, written by make (tools/log/module.mk).' \
	  'py="$(TOP)/build/venv/bin/python"; [ -x "$$py" ] || py=/usr/bin/python3' \
	  'export PYTHONPYCACHEPREFIX="$(TOP)/build/pycache"  # no __pycache__ in tools/log' \
	  'export HYQ_LOG_VERSION="$(HYQ_VERSION)"  # hyq-log --version' \
	  'export HYQ_GRADE="$(O)/bin/hyq-grade"  # hyq-log events grades a log with the truth' \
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
INTEG_CHECKS += $(TOP)/tools/log/check_export.sh $(TOP)/tools/log/check_events.sh \
                $(TOP)/tools/log/check_stats.sh $(TOP)/tools/log/check_fig4.sh \
                $(TOP)/tools/log/check_view.sh $(TOP)/tools/log/check_contacts.sh
integ: viewer
endif

# hyq-log view/video (tools/log/README.md): three.js, esbuild and playwright-core from npm, at
# the versions of tools/log/viewer/package-lock.json, into build/viewer/node_modules (node and
# npm: tools/deps.sh view); the page's script bundled with three.js into build/viewer/viewer.js.
# Only `make viewer` (and make demo, make test) builds them: a plain make needs no node.
VIEWER_DIR := $(TOP)/build/viewer
VIEWER_NPM := $(VIEWER_DIR)/node_modules/.stamp
VIEWER_JS  := $(VIEWER_DIR)/viewer.js
$(VIEWER_NPM): $(TOP)/tools/log/viewer/package.json $(TOP)/tools/log/viewer/package-lock.json \
               | $(TOP)/build/.deps-view
	@echo "  NPM   $(VIEWER_DIR)"
	$(Q)mkdir -p $(VIEWER_DIR) && cp $^ $(VIEWER_DIR)/
	$(Q)cd $(VIEWER_DIR) && npm ci --ignore-scripts --no-audit --no-fund --loglevel=error >/dev/null
	$(Q)touch $@
$(VIEWER_JS): $(TOP)/tools/log/viewer/main.js $(VIEWER_NPM)
	@echo "  BUNDLE $@"
	$(Q)NODE_PATH=$(VIEWER_DIR)/node_modules $(VIEWER_DIR)/node_modules/.bin/esbuild \
	  $(TOP)/tools/log/viewer/main.js --bundle --minify --format=iife --target=es2020 \
	  --legal-comments=inline --log-level=warning --outfile=$@.tmp && mv $@.tmp $@
.PHONY: viewer
viewer: $(VIEWER_JS) $(O)/bin/hyq-log

.PHONY: log-clean
clean: log-clean
log-clean:
	rm -rf $(PY_DIR) $(TOP)/build/pycache $(VIEWER_DIR)

# hyq-grade: a log's reflexes and touchdowns against the simulator's truth, with the sim rig's
# own grader (sim_rig/event_grade.c: pure C, no ODE), for hyq-log events and by hand.
HYQ_GRADE_SRC := tools/log/hyq_grade.c sim_rig/event_grade.c sim_rig/jw.c
$(foreach s,$(HYQ_GRADE_SRC),$(eval $(s)_FLAGS += $(LCM_CFLAGS) $(SIM_SYS_CFLAGS)))
$(eval $(call hyq_bin,hyq-grade,$(HYQ_GRADE_SRC),hyqmodel hyqlcm,$(LCM_LIBS)))
