# SocketCAN backend of the HAL: socketcan://IF[,IF...][?opts] (hal/socketcan/sc_url.h).
HAL_SRC += hal/socketcan/socketcan.c hal/socketcan/sc_url.c
