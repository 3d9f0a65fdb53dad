/* The URDF table (robot/hyq_urdf.h). */
#include "robot/hyq_urdf.h"

#include "robot/hyq_urdf.inc"
