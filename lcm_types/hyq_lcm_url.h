/* Which LCM URLs the project's programs accept: one check, used before every lcm_create.
 *
 * liblcm takes any "provider://network?options" and has providers this project neither uses
 * nor tests; some abort the process on a URL that merely points nowhere (tcpq://127.0.0.1:1:
 * FD_SET(-1) in lcm_handle_timeout), and udpm's own parser takes "1.2.3" or port "7667junk".
 * Accepted:
 *   udpm://A.B.C.D:PORT[?OPT&...]  A.B.C.D a dotted-quad IPv4 multicast address (224-239),
 *                                  PORT 1..65535; OPT ttl=0..255 or recv_buf_size=1..2^30,
 *                                  each at most once
 *   memq://                        in-process, nothing after the scheme
 *   file://PATH[?OPT&...]          only with HYQ_LCM_URL_LOG (a program meant to read or write
 *                                  a log); OPT mode=r|w|a, speed=X (X >= 0), start_timestamp=N
 * NULL or "" means the default: $LCM_DEFAULT_URL when set and not empty (LCM's own convention,
 * as lcm_create(NULL) does), else HYQ_LCM_DEFAULT_URL; checked the same way. */
#ifndef HYQ_LCM_URL_H
#define HYQ_LCM_URL_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

#define HYQ_LCM_URL_LOG 1u /* file:// allowed too */

/* The URL to pass to lcm_create (url itself, $LCM_DEFAULT_URL or HYQ_LCM_DEFAULT_URL), or NULL
 * with the reason in err (the URL and what is wrong with it; err may be NULL). */
const char *hyq_lcm_url(const char *url, unsigned flags, char *err, size_t err_len);

#ifdef __cplusplus
}
#endif

#endif
