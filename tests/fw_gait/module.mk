# Unit tests of the gait modules cpg_, contact_, reflex_ (firmware/README.md). Each test links
# its module's source directly rather than libhyqfw, so a module is tested on its own.
$(eval $(call hyq_test,test_reflex,tests/fw_gait/test_reflex.c firmware/reflex.c firmware/ctl_event.c robot/hyq_model.c,,))
$(eval $(call hyq_test,test_contact,tests/fw_gait/test_contact.c firmware/contact.c,,))
$(eval $(call hyq_test,test_cpg,tests/fw_gait/test_cpg.c firmware/cpg.c,,))
$(eval $(call hyq_bench,bench_gait,tests/fw_gait/bench_gait.c firmware/cpg.c firmware/contact.c firmware/reflex.c firmware/ctl_event.c robot/hyq_model.c,,))
