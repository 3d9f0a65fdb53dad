# HAL sim backend (hal/sim/hal_sim.h): hyq-sim over LCM. LCM flags come from hal/module.mk.
HAL_SRC += hal/sim/hal_sim.c
