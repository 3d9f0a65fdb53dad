/* The patched liblcm's memq:// provider (tools/lcm/patches/0005): messages arrive whole, in
 * order, also when a handler publishes; a steady stream allocates nothing once warm; a burst's
 * spares are bounded in number and size; an over-long channel is refused. The allocator calls
 * of liblcm (static, linked into this test) are counted through -Wl,--wrap. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>
#include <lcm/lcm.h>

#include "tests/common/alloc_count.h"

enum { MAX_LEN = 100 * 1024, N_SEEN = 256 };

typedef struct {
    lcm_t *lcm;
    int sent;             /* messages published: message k carries pat(k, .) */
    int n;                /* messages received */
    int bad;              /* content, size or order wrong */
    unsigned len[N_SEEN]; /* sizes received, in order */
    int republish;        /* the "A" handler publishes this many on "B" */
} rx_t;

static uint8_t buf[MAX_LEN];

/* Byte i of message k: a pattern a copy that mixes messages or offsets gets wrong. */
static uint8_t pat(int k, unsigned i)
{
    return (uint8_t)(k * 31 + (int)i * 7 + 1);
}

static void fill(rx_t *rx, unsigned len)
{
    int k = rx->sent++;
    for (unsigned i = 0; i < len; i++) {
        buf[i] = pat(k, i);
    }
}

static void on_msg(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    rx_t *rx = user;
    const uint8_t *d = rbuf->data;
    int k = rx->n;
    for (unsigned i = 0; i < rbuf->data_size; i++) {
        if (d[i] != pat(k, i)) {
            rx->bad++;
            break;
        }
    }
    if (k < N_SEEN) {
        rx->len[k] = rbuf->data_size;
    }
    rx->n++;
    if (channel[0] == 'A' && rx->republish > 0) {
        rx->republish--;
        fill(rx, 10); /* nothing else queued: "B" comes next */
        assert_int_equal(lcm_publish(rx->lcm, "B", buf, 10), 0);
    }
}

static int setup(void **state)
{
    static rx_t rx;
    memset(&rx, 0, sizeof rx);
    rx.lcm = lcm_create("memq://");
    if (!rx.lcm) {
        return -1;
    }
    lcm_subscribe(rx.lcm, "A", on_msg, &rx);
    lcm_subscribe(rx.lcm, "B", on_msg, &rx);
    *state = &rx;
    return 0;
}

static int teardown(void **state)
{
    rx_t *rx = *state;
    lcm_destroy(rx->lcm);
    return 0;
}

/* Drain the queue; returns the number handled. */
static int drain(rx_t *rx)
{
    int n = 0;
    while (lcm_handle_timeout(rx->lcm, 0) > 0) {
        n++;
    }
    return n;
}

static void test_order_and_content(void **state)
{
    rx_t *rx = *state;
    static const unsigned sizes[] = {0, 1, 154, 2000, 1024, 1025, 70000, 3, 632, 65536};
    int k = 0;
    for (int round = 0; round < 3; round++) {
        for (size_t j = 0; j < sizeof sizes / sizeof sizes[0]; j++, k++) {
            fill(rx, sizes[j]);
            assert_int_equal(lcm_publish(rx->lcm, "A", buf, sizes[j]), 0);
            if (round == 0) {
                assert_int_equal(drain(rx), 1); /* one at a time */
            }
        }
        if (round > 0) {
            assert_int_equal(drain(rx), (int)(sizeof sizes / sizeof sizes[0])); /* queued */
        }
    }
    assert_int_equal(rx->n, k);
    assert_int_equal(rx->bad, 0);
    for (int i = 0; i < k; i++) {
        assert_int_equal(rx->len[i], sizes[i % (int)(sizeof sizes / sizeof sizes[0])]);
    }
}

static void test_handler_publishes(void **state)
{
    rx_t *rx = *state;
    rx->republish = 5;
    for (int k = 0; k < 5; k++) {
        fill(rx, 400);
        assert_int_equal(lcm_publish(rx->lcm, "A", buf, 400), 0);
        assert_int_equal(drain(rx), 2); /* A, then the B its handler published */
    }
    assert_int_equal(rx->n, 10);
    assert_int_equal(rx->bad, 0);
    assert_int_equal(rx->len[1], 10);
}

/* The trial's stream: five messages a tick, 154-632 bytes, some queued together. */
static void test_steady_stream_allocates_nothing(void **state)
{
    rx_t *rx = *state;
    static const unsigned tick[] = {404, 345, 524, 632, 154};
    long a0 = 0, f0 = 0;
    for (int t = 0; t < 1100; t++) {
        if (t == 100) {
            a0 = alloc_count_allocs();
            f0 = alloc_count_frees();
        }
        for (int j = 0; j < 5; j++) {
            fill(rx, tick[j]);
            assert_int_equal(lcm_publish(rx->lcm, "A", buf, tick[j]), 0);
            if (j % 2 == 1) {
                drain(rx);
            }
        }
        drain(rx);
    }
    assert_int_equal(rx->n, 1100 * 5);
    assert_int_equal(rx->bad, 0);
    assert_int_equal(alloc_count_allocs() - a0, 0);
    assert_int_equal(alloc_count_frees() - f0, 0);
}

/* 100 queued at once: 32 are kept for reuse, the other 68 freed (message and data each). */
static void test_burst_spares_bounded(void **state)
{
    rx_t *rx = *state;
    for (int k = 0; k < 100; k++) {
        fill(rx, 200);
        assert_int_equal(lcm_publish(rx->lcm, "A", buf, 200), 0);
    }
    long f0 = alloc_count_frees();
    assert_int_equal(drain(rx), 100);
    assert_int_equal(rx->bad, 0);
    assert_int_equal(alloc_count_frees() - f0, 2 * (100 - 32));
    /* a message over 64 KiB is freed after dispatch even with room among the spares */
    fill(rx, 70000);
    assert_int_equal(lcm_publish(rx->lcm, "A", buf, 70000), 0);
    f0 = alloc_count_frees();
    assert_int_equal(drain(rx), 1);
    assert_int_equal(alloc_count_frees() - f0, 2);
    assert_int_equal(rx->bad, 0);
}

static void test_long_channel_refused(void **state)
{
    rx_t *rx = *state;
    char ch[80];
    memset(ch, 'A', sizeof ch);
    ch[64] = '\0'; /* 64 > LCM_MAX_CHANNEL_NAME_LENGTH */
    lcm_subscribe(rx->lcm, ch, on_msg, rx);
    assert_int_equal(lcm_publish(rx->lcm, ch, buf, 8), -1);
    ch[63] = '\0'; /* 63: the longest allowed */
    lcm_subscribe(rx->lcm, ch, on_msg, rx);
    fill(rx, 8);
    assert_int_equal(lcm_publish(rx->lcm, ch, buf, 8), 0);
    assert_int_equal(drain(rx), 1);
    assert_int_equal(rx->n, 1);
    assert_int_equal(rx->bad, 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_order_and_content, setup, teardown),
        cmocka_unit_test_setup_teardown(test_handler_publishes, setup, teardown),
        cmocka_unit_test_setup_teardown(test_steady_stream_allocates_nothing, setup, teardown),
        cmocka_unit_test_setup_teardown(test_burst_spares_bounded, setup, teardown),
        cmocka_unit_test_setup_teardown(test_long_channel_refused, setup, teardown),
    };
    return cmocka_run_group_tests_name("lcm_memq", tests, NULL, NULL);
}
