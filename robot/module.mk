# The robot description (joint names, ranges, stand pose, the URDF table robot/hyq_urdf.*) and
# the I/O types (robot/hyq_io.h): pure C, no LCM, shared by every layer (firmware, HAL backends,
# LCM types, sim rig, tools).
$(eval $(call hyq_lib,hyqmodel,robot/hyq_model.c robot/hyq_urdf.c))
