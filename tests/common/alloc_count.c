#include "tests/common/alloc_count.h"

#include <stddef.h>

static long n_allocs, n_frees;

void *__real_malloc(size_t n);
void *__real_calloc(size_t a, size_t b);
void *__real_realloc(void *p, size_t n);
void __real_free(void *p);
void *__wrap_malloc(size_t n);
void *__wrap_calloc(size_t a, size_t b);
void *__wrap_realloc(void *p, size_t n);
void __wrap_free(void *p);

void *__wrap_malloc(size_t n)
{
    n_allocs++;
    return __real_malloc(n);
}

void *__wrap_calloc(size_t a, size_t b)
{
    n_allocs++;
    return __real_calloc(a, b);
}

void *__wrap_realloc(void *p, size_t n)
{
    n_allocs++;
    return __real_realloc(p, n);
}

void __wrap_free(void *p)
{
    if (p) {
        n_frees++;
    }
    __real_free(p);
}

long alloc_count_allocs(void)
{
    return n_allocs;
}

long alloc_count_frees(void)
{
    return n_frees;
}
