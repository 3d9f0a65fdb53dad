#include "hal/hal.h"

#include <errno.h>
#include <math.h>
#include <stddef.h>
#include <string.h>

extern const hal_ops_t hal_sim_ops;       /* hal/sim/ */
extern const hal_ops_t hal_socketcan_ops; /* hal/socketcan/ */
extern const hal_ops_t hal_mem_ops;       /* hal/mem/ */

static const hal_ops_t *const backends[] = {&hal_sim_ops, &hal_socketcan_ops, &hal_mem_ops};

/* The backend of url's scheme, and the rest after "://"; NULL with *rc set if none. */
static const hal_ops_t *find_backend(const char *url, const char **rest, int *rc)
{
    const char *sep = url != NULL ? strstr(url, "://") : NULL;
    if (sep == NULL || sep == url) {
        *rc = -EINVAL;
        return NULL;
    }
    size_t n = (size_t)(sep - url);
    for (size_t i = 0; i < sizeof backends / sizeof backends[0]; i++) {
        const hal_ops_t *ops = backends[i];
        if (strlen(ops->scheme) == n && strncmp(ops->scheme, url, n) == 0) {
            *rest = sep + 3;
            return ops;
        }
    }
    *rc = -ENOENT;
    return NULL;
}

int hal_open(hal_t *h, const char *url)
{
    if (h == NULL || url == NULL) {
        return -EINVAL;
    }
    h->ops = NULL;
    h->ctx = NULL;
    const char *rest = NULL;
    int rc = 0;
    const hal_ops_t *ops = find_backend(url, &rest, &rc);
    if (ops == NULL) {
        return rc;
    }
    void *ctx = NULL;
    rc = ops->open(&ctx, rest);
    if (rc < 0) {
        return rc;
    }
    h->ops = ops;
    h->ctx = ctx;
    return rc;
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

int hal_events(hal_t *h, hal_event_t *out, int max)
{
    if (h->ops == NULL || h->ops->events == NULL) {
        return -ENOSYS;
    }
    if (out == NULL || max < 0) {
        return -EINVAL;
    }
    return max == 0 ? 0 : h->ops->events(h->ctx, out, max);
}

int hal_stats(const hal_t *h, hal_stats_t *out)
{
    if (h->ops == NULL || h->ops->stats == NULL) {
        return -ENOSYS;
    }
    if (out == NULL) {
        return -EINVAL;
    }
    memset(out, 0, sizeof *out);
    out->backend = h->ops->scheme;
    return h->ops->stats(h->ctx, out);
}

void hal_stats_show(hal_stats_t *st, const char *name, int64_t value)
{
    if (st->n >= 0 && st->n < HAL_STATS_MAX) {
        st->shown[st->n].name = name;
        st->shown[st->n].value = value;
        st->n++;
    }
}

int hal_lcm_url(const char *url, hal_lcm_info_t *out)
{
    if (out == NULL) {
        return -EINVAL;
    }
    memset(out, 0, sizeof *out);
    const char *rest = NULL;
    int rc = 0;
    const hal_ops_t *ops = find_backend(url, &rest, &rc);
    if (ops == NULL) {
        return rc;
    }
    return ops->lcm_url != NULL ? ops->lcm_url(rest, out) : -ENOSYS;
}

int hal_all_finite(const double *v, int n)
{
    for (int i = 0; i < n; i++) {
        if (!isfinite(v[i])) {
            return 0;
        }
    }
    return 1;
}

int hal_cmd_ok(const hyq_cmd_t *cmd)
{
    for (int i = 0; i < HYQ_N_JOINTS; i++) {
        if (cmd->mode[i] > HYQ_MODE_PD) {
            return 0;
        }
    }
    return hal_all_finite(cmd->q_des_rad, HYQ_N_JOINTS) &&
           hal_all_finite(cmd->qd_des_rad_s, HYQ_N_JOINTS) &&
           hal_all_finite(cmd->tau_ff_nm, HYQ_N_JOINTS) &&
           hal_all_finite(cmd->kp_nm_rad, HYQ_N_JOINTS) &&
           hal_all_finite(cmd->kd_nm_s_rad, HYQ_N_JOINTS);
}
