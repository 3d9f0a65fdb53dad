/* The bus tools' interface list (tools/can/iflist.h). */
#include "tools/can/iflist.h"

#include <stdio.h>
#include <string.h>

int iflist_from_args(const char *prog, int n_args, char *const *args, char *buf, size_t bufsz,
                     const char **names, int max)
{
    if (n_args < 1) {
        fprintf(stderr, "%s: no CAN interfaces given (IF[,IF...], e.g. can0,can1)\n", prog);
        return -1;
    }
    if (n_args > 1) {
        /* Show the one spelling that works: the arguments joined with commas. */
        char joined[256] = "";
        size_t used = 0;
        for (int i = 0; i < n_args && used < sizeof joined; i++) {
            int w = snprintf(joined + used, sizeof joined - used, "%s%s", i ? "," : "", args[i]);
            used += w > 0 ? (size_t)w : 0;
        }
        fprintf(stderr,
                "%s: interfaces are one comma-separated argument, as in the HAL URL "
                "(socketcan://IF,IF,...), not separate arguments: %s\n",
                prog, joined);
        return -1;
    }
    size_t len = strlen(args[0]);
    if (len + 1 > bufsz) {
        fprintf(stderr, "%s: interface list '%s' is too long\n", prog, args[0]);
        return -1;
    }
    memcpy(buf, args[0], len + 1);
    int n = 0;
    char *p = buf;
    for (;;) {
        char *comma = strchr(p, ',');
        if (comma != NULL) {
            *comma = '\0';
        }
        size_t l = strlen(p);
        if (l == 0 || l > IFLIST_NAME_MAX) {
            fprintf(stderr, "%s: interface list '%s': %s name%s%s (1 to %d characters each)\n",
                    prog, args[0], l == 0 ? "an empty" : "a too long", l ? " " : "", p,
                    IFLIST_NAME_MAX);
            return -1;
        }
        for (int i = 0; i < n; i++) {
            if (strcmp(names[i], p) == 0) {
                fprintf(stderr, "%s: interface list '%s': %s twice\n", prog, args[0], p);
                return -1;
            }
        }
        if (n == max) {
            fprintf(stderr, "%s: interface list '%s': at most %d interfaces\n", prog, args[0], max);
            return -1;
        }
        names[n++] = p;
        if (comma == NULL) {
            return n;
        }
        p = comma + 1;
    }
}
