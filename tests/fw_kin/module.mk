# fw_kin: kinematics, GRF estimate, trunk virtual model and joint control (firmware/kin.c,
# grf.c, trunk.c, jctl.c). The tests link the module sources directly, not libhyqfw, so that
# another module's work in progress cannot break them. oracle.cc is an independent Eigen chain
# built from the URDF file itself (HYQ_URDF, default ../shared/data/hyq/hyq.urdf).
FWK_SRC := firmware/kin.c robot/hyq_model.c robot/hyq_urdf.c
HYQ_URDF ?= $(abspath $(TOP)/../shared/data/hyq/hyq.urdf)
tests/fw_kin/oracle.cc_FLAGS := $(EIGEN_CFLAGS) -DHYQ_URDF_DEFAULT='"$(HYQ_URDF)"'

$(eval $(call hyq_test,test_kin,tests/fw_kin/test_kin.c tests/fw_kin/oracle.cc $(FWK_SRC),,))
$(eval $(call hyq_test,test_grf,tests/fw_kin/test_grf.c tests/fw_kin/oracle.cc firmware/grf.c $(FWK_SRC),,))
$(eval $(call hyq_test,test_dyn,tests/fw_kin/test_dyn.c tests/fw_kin/oracle.cc firmware/dyn.c $(FWK_SRC),,))
$(eval $(call hyq_test,test_jctl,tests/fw_kin/test_jctl.c firmware/jctl.c robot/hyq_model.c,,))
$(eval $(call hyq_test,test_trunk,tests/fw_kin/test_trunk.c firmware/trunk.c firmware/grf.c $(FWK_SRC),,))
$(eval $(call hyq_bench,bench_fwk,tests/fw_kin/bench_fwk.c firmware/jctl.c firmware/trunk.c firmware/grf.c $(FWK_SRC),,))
# Closed loop on the ODE rig (needs libhyqsim and ODE; not part of the pure unit tests above).
tests/fw_kin/test_fwk_sim.c_FLAGS := $(LCM_CFLAGS) $(SIM_SYS_CFLAGS)
$(eval $(call hyq_test,test_fwk_sim,tests/fw_kin/test_fwk_sim.c firmware/jctl.c firmware/trunk.c firmware/grf.c $(FWK_SRC),hyqsim,$(ODE_LIBS)))
