# HAL mem backend (hal/mem/hal_mem.h): a simulator in the same process, through a mailbox.
HAL_SRC += hal/mem/hal_mem.c
