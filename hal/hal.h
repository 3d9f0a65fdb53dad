/* Hardware abstraction layer: the controller's only way to the robot.
 *
 * A backend is a small ops struct chosen by the URL's scheme:
 *   sim://[LCM-URL]                  hyq-sim (or the in-process sim) over LCM; lockstep-aware.
 *                                    sim:// alone uses HYQ_LCM_DEFAULT_URL.
 *   socketcan://can0,can1,can2,can3  the valve boards on SocketCAN (any number of buses).
 * The cycle, as hyqctl runs it:
 *   hal_wait(h, timeout_us)  -> 1: a new state is ready, 0: timeout, <0: -errno
 *   hal_read(h, &state)      -> 0 or -errno (the state of this cycle)
 *   ... ctl_step ...
 *   hal_write(h, &cmd)       -> 0 or -errno (the command answering that state)
 *   hal_safe(h)              -> every joint to its safe state now (also done by hal_close)
 * Return values: 0 or a positive count on success, a negative errno on failure. Optional ops
 * may be NULL; the wrappers then answer -ENOSYS. */
#ifndef HAL_H
#define HAL_H

#include <stdint.h>

#include "hal/hyq_io.h"

typedef struct hal_ops {
    const char *scheme; /* "sim", "socketcan" */
    /* rest: the URL after "scheme://"; ctx receives the backend's state. */
    int (*open)(void **ctx, const char *rest);
    int (*wait)(void *ctx, int64_t timeout_us);
    int (*read)(void *ctx, hyq_state_t *out);
    int (*write)(void *ctx, const hyq_cmd_t *cmd);
    int (*safe)(void *ctx);
    void (*close)(void *ctx);
} hal_ops_t;

typedef struct {
    const hal_ops_t *ops;
    void *ctx;
} hal_t;

/* Opens the backend named by url's scheme. -EINVAL on a malformed URL, -ENOENT on an unknown
 * scheme; otherwise what the backend's open returns. On failure *h is left closed. */
int hal_open(hal_t *h, const char *url);
int hal_wait(hal_t *h, int64_t timeout_us);
int hal_read(hal_t *h, hyq_state_t *out);
int hal_write(hal_t *h, const hyq_cmd_t *cmd);
int hal_safe(hal_t *h);
void hal_close(hal_t *h);

#endif
