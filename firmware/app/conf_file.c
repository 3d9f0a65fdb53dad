#include "firmware/app/conf_file.h"

#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

enum { CONF_FILE_MAX = 64 * 1024 };

int conf_file_load(const char *prog, const char *path, ctl_config_t *cfg)
{
    /* O_NONBLOCK: a FIFO would block the open until a writer came (hyqctl hung); it is refused
     * below like a directory, which opens and then fails to read */
    int fd = open(path, O_RDONLY | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) {
        fprintf(stderr, "%s: open(%s): %s\n", prog, path, strerror(errno));
        return -1;
    }
    struct stat st;
    if (fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
        fprintf(stderr, "%s: %s: not a regular file (a config is a text file of key = value)\n",
                prog, path);
        close(fd);
        return -1;
    }
    FILE *f = fdopen(fd, "r");
    if (f == NULL) {
        fprintf(stderr, "%s: fdopen(%s): %s\n", prog, path, strerror(errno));
        close(fd);
        return -1;
    }
    char *text = malloc(CONF_FILE_MAX);
    if (text == NULL) {
        fprintf(stderr, "%s: malloc: out of memory\n", prog);
        fclose(f);
        return -1;
    }
    size_t len = fread(text, 1, CONF_FILE_MAX - 1, f);
    int bad = ferror(f); /* a directory, for one */
    int more = !bad && fgetc(f) != EOF;
    if (fclose(f) != 0) {
        bad = 1;
    }
    if (bad || more) {
        fprintf(stderr, "%s: %s: %s\n", prog, path, bad ? "fread failed" : "larger than 64 KiB");
        free(text);
        return -1;
    }
    text[len] = '\0';
    if (memchr(text, '\0', len) != NULL) {
        fprintf(stderr, "%s: %s: not a text file (NUL byte)\n", prog, path);
        free(text);
        return -1;
    }
    char err[160];
    int rc = ctl_config_parse(cfg, text, err, sizeof err);
    free(text);
    if (rc != 0) {
        fprintf(stderr, "%s: %s: %s\n", prog, path, err);
        return -1;
    }
    return 0;
}

int conf_file_print(const char *prog, const ctl_config_t *cfg, FILE *f)
{
    int need = ctl_config_format(cfg, NULL, 0);
    char *buf = need >= 0 ? malloc((size_t)need + 1) : NULL;
    if (buf == NULL) {
        fprintf(stderr, "%s: malloc: out of memory\n", prog);
        return -1;
    }
    ctl_config_format(cfg, buf, (size_t)need + 1);
    int bad = fputs(buf, f) == EOF || fflush(f) != 0;
    if (bad) {
        fprintf(stderr, "%s: writing the config failed\n", prog);
    }
    free(buf);
    return bad ? -1 : 0;
}
