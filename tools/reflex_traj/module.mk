# reflex-traj: CSV of the firmware's elevator reflex; fig3.png (paper Fig. 3) drawn from it.
# Links firmware/reflex.c alone (not libhyqfw), so the tool needs only its own module.
$(eval $(call hyq_bin,reflex-traj,tools/reflex_traj/reflex_traj.c firmware/reflex.c firmware/ctl_event.c robot/hyq_model.c,,))
INTEG_CHECKS += $(TOP)/tools/reflex_traj/check_reflex_traj.sh
FIGURES += $(O)/figures/fig3.png

$(O)/figures/fig3.png: $(O)/bin/reflex-traj $(TOP)/tools/reflex_traj/fig3.py
	@mkdir -p $(@D)
	@echo "  FIG   $@"
	$(Q)/usr/bin/python3 $(TOP)/tools/reflex_traj/fig3.py --tool "$(RUN) $(O)/bin/reflex-traj" \
	  --out $@
