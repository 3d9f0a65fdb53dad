#include "hal/hal.h"

#include <errno.h>
#include <stddef.h>
#include <string.h>

extern const hal_ops_t hal_sim_ops;       /* hal/sim/ */
extern const hal_ops_t hal_socketcan_ops; /* hal/socketcan/ */

static const hal_ops_t *const backends[] = {&hal_sim_ops, &hal_socketcan_ops};

int hal_open(hal_t *h, const char *url)
{
    if (h == NULL || url == NULL) {
        return -EINVAL;
    }
    h->ops = NULL;
    h->ctx = NULL;
    const char *sep = strstr(url, "://");
    if (sep == NULL || sep == url) {
        return -EINVAL;
    }
    size_t n = (size_t)(sep - url);
    for (size_t i = 0; i < sizeof backends / sizeof backends[0]; i++) {
        const hal_ops_t *ops = backends[i];
        if (strlen(ops->scheme) == n && strncmp(ops->scheme, url, n) == 0) {
            void *ctx = NULL;
            int rc = ops->open(&ctx, sep + 3);
            if (rc < 0) {
                return rc;
            }
            h->ops = ops;
            h->ctx = ctx;
            return rc;
        }
    }
    return -ENOENT;
}

int hal_wait(hal_t *h, int64_t timeout_us)
{
    return (h->ops && h->ops->wait) ? h->ops->wait(h->ctx, timeout_us) : -ENOSYS;
}

int hal_read(hal_t *h, hyq_state_t *out)
{
    return (h->ops && h->ops->read) ? h->ops->read(h->ctx, out) : -ENOSYS;
}

int hal_write(hal_t *h, const hyq_cmd_t *cmd)
{
    return (h->ops && h->ops->write) ? h->ops->write(h->ctx, cmd) : -ENOSYS;
}

int hal_safe(hal_t *h)
{
    return (h->ops && h->ops->safe) ? h->ops->safe(h->ctx) : -ENOSYS;
}

void hal_close(hal_t *h)
{
    if (h->ops) {
        if (h->ops->safe) {
            (void)h->ops->safe(h->ctx);
        }
        if (h->ops->close) {
            h->ops->close(h->ctx);
        }
    }
    h->ops = NULL;
    h->ctx = NULL;
}
