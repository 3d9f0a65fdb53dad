/* conf_file: the controller's config file (docs/hyqctl.conf) in and out, for hyqctl and
 * hyq-trial alike. The file is input from outside: at most 64 KiB, text (no NUL byte), every
 * line checked by ctl_config_parse; a refused file changes nothing and the message names the
 * file, line and key. Messages go to stderr, prefixed with prog. */
#ifndef CONF_FILE_H
#define CONF_FILE_H

#include <stdio.h>

#include "firmware/ctl.h"

/* Applies FILE on top of *cfg. 0, or -1 (stderr says why). */
int conf_file_load(const char *prog, const char *path, ctl_config_t *cfg);
/* Writes cfg as a documented config file to f. 0, or -1 (stderr says why). */
int conf_file_print(const char *prog, const ctl_config_t *cfg, FILE *f);

#endif
