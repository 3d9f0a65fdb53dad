/* Allocator calls of a program counted at link time: link tests/common/alloc_count.c with
 * $(ALLOC_WRAP) (the top Makefile: -Wl,--wrap for malloc, calloc, realloc and free). Counts the
 * calls made from the program's own objects and static libraries (liblcm.a, the firmware), not
 * from shared libraries (glib, ODE, libc itself). */
#ifndef HYQ_ALLOC_COUNT_H
#define HYQ_ALLOC_COUNT_H

/* malloc, calloc and realloc calls so far */
long alloc_count_allocs(void);
/* free calls with a non-NULL pointer so far */
long alloc_count_frees(void);

#endif
