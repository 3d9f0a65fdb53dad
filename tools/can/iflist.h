/* The one syntax for a list of CAN interfaces in the bus tools: a single comma-separated
 * argument, "can0,can1,can2,can3", as in the HAL URL (socketcan://can0,can1,...). Space-separated
 * interfaces (several arguments, candump's way) are refused with a message that shows the
 * comma-separated spelling. */
#ifndef TOOLS_CAN_IFLIST_H
#define TOOLS_CAN_IFLIST_H

#include <stddef.h>

enum { IFLIST_NAME_MAX = 15 }; /* IFNAMSIZ - 1 */

/* The interfaces of the n_args positional arguments args: exactly one, split at commas into
 * buf (bufsz bytes) and names (at most max). Refused, with a message on stderr starting with
 * prog: no argument, several arguments, an empty or too long name, a name twice, more than max.
 * Returns the number of names, or -1. */
int iflist_from_args(const char *prog, int n_args, char *const *args, char *buf, size_t bufsz,
                     const char **names, int max);

#endif
