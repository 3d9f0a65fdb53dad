/* The URDF table (hal/hyq_urdf.h). */
#include "hal/hyq_urdf.h"

#include "hal/hyq_urdf.inc"
