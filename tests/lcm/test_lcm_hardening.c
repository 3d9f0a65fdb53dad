/* The project's liblcm (tools/lcm/patches) on the read paths other than UDP, which
 * tests/lcm/check_lcm_probes.sh covers: a log file (0003) and a tcpq server (0002, 0004) that lie
 * about lengths. Each case has a well-formed control that must still work, and allocation is
 * measured (mallinfo2: bytes the heap holds), not assumed. */
#include <arpa/inet.h>
#include <malloc.h>
#include <netinet/in.h>
#include <setjmp.h>
#include <signal.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmocka.h>
#include <lcm/eventlog.h>
#include <lcm/lcm.h>

enum { CAP_BYTES = 128 * 1024 }; /* LCM_RECV_MAX_MESSAGE_SIZE of the patched liblcm */

static size_t heap_bytes(void)
{
    struct mallinfo2 mi = mallinfo2();
    return mi.arena + mi.hblkhd;
}

static void put32(FILE *f, uint32_t v)
{
    v = htonl(v);
    assert_int_equal(fwrite(&v, 4, 1, f), 1);
}

/* One raw event: magic, eventnum, timestamp, channel length, data length, channel, body. */
static void raw_event(FILE *f, int64_t num, const char *ch, uint32_t datalen, const void *body,
                      size_t body_len)
{
    put32(f, 0xEDA1DA01u);
    put32(f, 0);
    put32(f, (uint32_t)num);
    put32(f, 0);
    put32(f, (uint32_t)(1000 + num));
    put32(f, (uint32_t)strlen(ch));
    put32(f, datalen);
    assert_int_equal(fwrite(ch, 1, strlen(ch), f), strlen(ch));
    if (body_len > 0) {
        assert_int_equal(fwrite(body, 1, body_len, f), body_len);
    }
}

static lcm_eventlog_t *log_of(FILE *f, char *path)
{
    assert_int_equal(fclose(f), 0);
    lcm_eventlog_t *l = lcm_eventlog_create(path, "r");
    assert_non_null(l);
    return l;
}

static FILE *new_log(char *path)
{
    int fd = mkstemp(path);
    assert_true(fd >= 0);
    FILE *f = fdopen(fd, "wb");
    assert_non_null(f);
    return f;
}

/* An event over the cap is skipped and reading goes on with the next one. */
static void test_log_oversized_event_skipped(void **unused)
{
    (void)unused;
    char path[] = "/tmp/hyq-lcm-log-XXXXXX";
    FILE *f = new_log(path);
    static uint8_t big[CAP_BYTES + 1];
    raw_event(f, 0, "SMALL", 3, "abc", 3);               /* control */
    raw_event(f, 1, "BIG", sizeof big, big, sizeof big); /* one byte over the cap */
    raw_event(f, 2, "AFTER", 2, "ok", 2);
    lcm_eventlog_t *l = log_of(f, path);
    lcm_eventlog_event_t *e = lcm_eventlog_read_next_event(l);
    assert_non_null(e);
    assert_string_equal(e->channel, "SMALL");
    assert_int_equal(e->datalen, 3);
    lcm_eventlog_free_event(e);
    e = lcm_eventlog_read_next_event(l);
    assert_non_null(e);
    assert_string_equal(e->channel, "AFTER"); /* BIG skipped */
    assert_int_equal(e->eventnum, 2);
    assert_memory_equal(e->data, "ok", 2);
    lcm_eventlog_free_event(e);
    assert_null(lcm_eventlog_read_next_event(l));
    lcm_eventlog_destroy(l);
    unlink(path);
}

/* datalen 0x7FFFFFFF over 16 bytes of file: Debian's liblcm computes calloc(datalen + 1)
 * (int overflow), gets NULL and freads into it. Here: end of log, nothing allocated. */
static void test_log_huge_length(void **unused)
{
    (void)unused;
    char path[] = "/tmp/hyq-lcm-log-XXXXXX";
    FILE *f = new_log(path);
    raw_event(f, 0, "X", 0x7FFFFFFFu, "0123456789abcdef", 16);
    lcm_eventlog_t *l = log_of(f, path);
    size_t before = heap_bytes();
    assert_null(lcm_eventlog_read_next_event(l));
    assert_true(heap_bytes() < before + 1024 * 1024);
    lcm_eventlog_destroy(l);
    unlink(path);
}

/* ---- tcpq ---- */
static int recv_all(int fd, void *p, size_t n)
{
    for (size_t got = 0; got < n;) {
        ssize_t r = recv(fd, (char *)p + got, n - got, 0);
        if (r <= 0) {
            return -1;
        }
        got += (size_t)r;
    }
    return 0;
}

static void send32(int fd, uint32_t v)
{
    v = htonl(v);
    (void)send(fd, &v, 4, MSG_NOSIGNAL);
}

/* A tcpq server for one client: handshake, read one SUBSCRIBE, then send a PUBLISH frame with
 * the given channel length and data length (data_len bytes of body only if send_body). */
static pid_t fake_server(uint16_t *port, uint32_t channel_len, const char *channel,
                         uint32_t data_len, int send_body)
{
    int ls = socket(AF_INET, SOCK_STREAM, 0);
    assert_true(ls >= 0);
    struct sockaddr_in a;
    memset(&a, 0, sizeof a);
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    socklen_t alen = sizeof a;
    assert_int_equal(bind(ls, (struct sockaddr *)&a, sizeof a), 0);
    assert_int_equal(listen(ls, 1), 0);
    assert_int_equal(getsockname(ls, (struct sockaddr *)&a, &alen), 0);
    *port = ntohs(a.sin_port);
    pid_t pid = fork();
    assert_true(pid >= 0);
    if (pid > 0) {
        close(ls);
        return pid;
    }
    int c = accept(ls, NULL, NULL);
    uint32_t hello[2], sub[2];
    char name[64];
    if (c < 0 || recv_all(c, hello, sizeof hello) != 0) {
        _exit(1);
    }
    send32(c, 0x287617fau); /* server magic */
    send32(c, 0x0100u);
    if (recv_all(c, sub, sizeof sub) != 0 || ntohl(sub[1]) >= sizeof name ||
        recv_all(c, name, ntohl(sub[1])) != 0) {
        _exit(1);
    }
    send32(c, 1); /* PUBLISH */
    send32(c, channel_len);
    (void)send(c, channel, strlen(channel), MSG_NOSIGNAL);
    send32(c, data_len);
    if (send_body) {
        static char body[64];
        (void)send(c, body, data_len < sizeof body ? data_len : sizeof body, MSG_NOSIGNAL);
    }
    sleep(1); /* keep the connection open while the client reads */
    _exit(0);
}

static int n_received;
static uint32_t last_size;

static void on_msg(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    (void)channel;
    (void)user;
    n_received++;
    last_size = rbuf->data_size;
}

/* Connects to a fake server sending (channel_len, data_len); returns lcm_handle's result. */
static int tcpq_case(uint32_t channel_len, const char *channel, uint32_t data_len, int send_body,
                     size_t *heap_growth)
{
    uint16_t port;
    pid_t pid = fake_server(&port, channel_len, channel, data_len, send_body);
    char url[64];
    snprintf(url, sizeof url, "tcpq://127.0.0.1:%u", port);
    lcm_t *lcm = lcm_create(url);
    assert_non_null(lcm);
    assert_non_null(lcm_subscribe(lcm, ".*", on_msg, NULL));
    size_t before = heap_bytes();
    n_received = 0;
    int rc = lcm_handle(lcm);
    *heap_growth = heap_bytes() - before;
    lcm_destroy(lcm);
    kill(pid, SIGKILL);
    waitpid(pid, NULL, 0);
    return rc;
}

static void test_tcpq_lengths(void **unused)
{
    (void)unused;
    size_t grew;
    /* control: a well-formed frame arrives */
    assert_int_equal(tcpq_case(4, "TEST", 5, 1, &grew), 0);
    assert_int_equal(n_received, 1);
    assert_int_equal(last_size, 5);
    /* channel length 0xFFFFFFF0 (channel_len + 1 wrapped): disconnected, nothing delivered */
    assert_int_equal(tcpq_case(0xFFFFFFF0u, "", 5, 0, &grew), -1);
    assert_int_equal(n_received, 0);
    assert_true(grew < 1024 * 1024);
    /* 2 GiB announced: disconnected before allocating it */
    assert_int_equal(tcpq_case(4, "TEST", 0x7FFFFFF0u, 0, &grew), -1);
    assert_int_equal(n_received, 0);
    assert_true(grew < 1024 * 1024);
}

/* 0004: a tcpq LCM without a server has no descriptor; lcm_handle_timeout returns -1 (Debian's
 * passes -1 to FD_SET and aborts). */
static void test_handle_timeout_without_descriptor(void **unused)
{
    (void)unused;
    int s = socket(AF_INET, SOCK_STREAM, 0); /* a port with no listener: bind, never listen */
    struct sockaddr_in a;
    memset(&a, 0, sizeof a);
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    socklen_t alen = sizeof a;
    assert_int_equal(bind(s, (struct sockaddr *)&a, sizeof a), 0);
    assert_int_equal(getsockname(s, (struct sockaddr *)&a, &alen), 0);
    char url[64];
    snprintf(url, sizeof url, "tcpq://127.0.0.1:%u", ntohs(a.sin_port));
    lcm_t *lcm = lcm_create(url);
    assert_non_null(lcm);
    assert_int_equal(lcm_get_fileno(lcm), -1);
    assert_int_equal(lcm_handle_timeout(lcm, 10), -1);
    assert_int_equal(lcm_handle_timeout(lcm, -1), -1);
    lcm_destroy(lcm);
    close(s);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_log_oversized_event_skipped),
        cmocka_unit_test(test_log_huge_length),
        cmocka_unit_test(test_tcpq_lengths),
        cmocka_unit_test(test_handle_timeout_without_descriptor),
    };
    return cmocka_run_group_tests_name("lcm_hardening", tests, NULL, NULL);
}
