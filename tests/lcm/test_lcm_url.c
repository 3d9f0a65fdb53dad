/* hyq_lcm_url: the URLs the project accepts, the reasons it gives for the others, and the
 * default ($LCM_DEFAULT_URL, else HYQ_LCM_DEFAULT_URL). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "lcm_types/hyq_channels.h"
#include "lcm_types/hyq_lcm_url.h"

/* url is refused and the reason contains want (and names the URL). */
static void refused(const char *url, unsigned flags, const char *want)
{
    char err[256] = "";
    const char *got = hyq_lcm_url(url, flags, err, sizeof err);
    if (got != NULL || strstr(err, want) == NULL || strstr(err, url) == NULL) {
        fail_msg("'%s': got %s, error \"%s\", wanted one with \"%s\"", url, got ? got : "NULL", err,
                 want);
    }
}

static void accepted(const char *url, unsigned flags)
{
    char err[256] = "";
    const char *got = hyq_lcm_url(url, flags, err, sizeof err);
    if (got != url) {
        fail_msg("'%s' refused: %s", url, err);
    }
}

static void test_accepted(void **unused)
{
    (void)unused;
    accepted("udpm://239.255.76.67:7667?ttl=0", 0);
    accepted("udpm://239.255.76.67:7667", 0);
    accepted("udpm://224.0.0.1:1?ttl=255&recv_buf_size=2097152", 0);
    accepted("udpm://239.255.255.255:65535?recv_buf_size=1&ttl=1", 0);
    accepted("memq://", 0);
    accepted("file:///tmp/x.log", HYQ_LCM_URL_LOG);
    accepted("file://run.log?mode=w", HYQ_LCM_URL_LOG);
    accepted("file://run.log?speed=0.5&start_timestamp=123&mode=r", HYQ_LCM_URL_LOG);
}

/* Probe 3 of issue 13 and the other providers liblcm has but the project does not use. */
static void test_schemes(void **unused)
{
    (void)unused;
    refused("tcpq://127.0.0.1:1", 0, "scheme 'tcpq://' is not supported");
    refused("mpudpm://239.255.76.67:7667", 0, "scheme 'mpudpm://'");
    refused("file:///tmp/x.log", 0, "scheme 'file://'");         /* not where a log is meant */
    refused("UDPM://239.255.76.67:7667", 0, "scheme 'UDPM://'"); /* liblcm is case-sensitive */
    refused("239.255.76.67:7667", 0, "not an LCM URL");
    refused("udpm:/239.255.76.67:7667", 0, "not an LCM URL");
    refused("memq://x", 0, "memq:// takes nothing");
    refused("memq://?x=1", 0, "memq:// takes nothing");
}

/* What liblcm's own udpm parser would take (or read differently) but must not get. */
static void test_udpm_syntax(void **unused)
{
    (void)unused;
    refused("udpm://", 0, "the port is required");
    refused("udpm://239.255.76.67", 0, "the port is required"); /* liblcm: port 0 */
    refused("udpm://239.255.76.67:", 0, "port '' is not");
    refused("udpm://239.255.76.67:0", 0, "port '0' is not");
    refused("udpm://239.255.76.67:65536", 0, "port '65536' is not");
    refused("udpm://239.255.76.67:7667x", 0, "port '7667x' is not"); /* liblcm: 7667 */
    refused("udpm://239.255.76.67:07667", 0, "port '07667' is not"); /* liblcm: octal */
    refused("udpm://239.255.76.67:0x1df3", 0, "port '0x1df3' is not");
    refused("udpm://239.255.76.67:-1", 0, "port '-1' is not");
    refused("udpm://239.255.76:7667", 0, "not a dotted-quad"); /* inet_aton takes it */
    refused("udpm://239.255.76.67.1:7667", 0, "not a dotted-quad");
    refused("udpm://239.255.76.067:7667", 0, "not a dotted-quad"); /* inet_aton: octal */
    refused("udpm://239.255.256.67:7667", 0, "not a dotted-quad");
    refused("udpm://239..76.67:7667", 0, "not a dotted-quad");
    refused("udpm://localhost:7667", 0, "not a dotted-quad");
    refused("udpm://127.0.0.1:7667", 0, "is not multicast");
    refused("udpm://240.0.0.1:7667", 0, "is not multicast");
    refused("udpm://223.255.255.255:7667", 0, "is not multicast");
}

static void test_udpm_options(void **unused)
{
    (void)unused;
    refused("udpm://239.255.76.67:7667?", 0, "empty options");
    refused("udpm://239.255.76.67:7667?ttl", 0, "'ttl' is not KEY=VALUE");
    refused("udpm://239.255.76.67:7667?ttl=", 0, "'ttl=' is not KEY=VALUE");
    refused("udpm://239.255.76.67:7667?=0", 0, "'=0' is not KEY=VALUE");
    refused("udpm://239.255.76.67:7667?ttl=0&", 0, "empty option after '&'");
    refused("udpm://239.255.76.67:7667?ttl=256", 0, "ttl='256': expected a decimal in [0, 255]");
    refused("udpm://239.255.76.67:7667?ttl=-1", 0, "ttl='-1'");
    refused("udpm://239.255.76.67:7667?ttl=010", 0, "ttl='010'");
    refused("udpm://239.255.76.67:7667?ttl=0&ttl=1", 0, "option 'ttl' given twice");
    refused("udpm://239.255.76.67:7667?ttl=0?ttl=1", 0, "ttl='0?ttl=1'");
    refused("udpm://239.255.76.67:7667?recv_buf_size=0", 0, "recv_buf_size='0'");
    refused("udpm://239.255.76.67:7667?recv_buf_size=99999999999", 0, "recv_buf_size=");
    refused("udpm://239.255.76.67:7667?transmit_only=1", 0, "unknown option 'transmit_only'");
    refused("udpm://239.255.76.67:7667?TTL=0", 0, "unknown option 'TTL'");
}

static void test_file_options(void **unused)
{
    (void)unused;
    refused("file://", HYQ_LCM_URL_LOG, "expected file://PATH");
    refused("file://?mode=r", HYQ_LCM_URL_LOG, "expected file://PATH");
    refused("file://x.log?mode=q", HYQ_LCM_URL_LOG, "mode='q': expected r, w or a");
    refused("file://x.log?speed=-1", HYQ_LCM_URL_LOG, "speed='-1'");
    refused("file://x.log?speed=nan", HYQ_LCM_URL_LOG, "speed='nan'");
    refused("file://x.log?speed=1e999", HYQ_LCM_URL_LOG, "speed='1e999'");
    refused("file://x.log?start_timestamp=x", HYQ_LCM_URL_LOG, "start_timestamp='x'");
    refused("file://x.log?rate=1", HYQ_LCM_URL_LOG, "unknown option 'rate'");
}

static void test_characters(void **unused)
{
    (void)unused;
    refused("udpm://239.255.76.67:7667 ?ttl=0", 0, "character 26 is not printable ASCII");
    refused("udpm://239.255.76.67:7667\t", 0, "character 26 is not printable ASCII");
    char url[300];
    memset(url, '1', sizeof url - 1);
    memcpy(url, "udpm://", 7);
    url[sizeof url - 1] = '\0';
    char err[512] = "";
    assert_null(hyq_lcm_url(url, 0, err, sizeof err));
    assert_non_null(strstr(err, "longer than 255 characters"));
    /* no error buffer: refused all the same, nothing written */
    assert_null(hyq_lcm_url("tcpq://127.0.0.1:1", 0, NULL, 0));
    char small[8] = "xxxxxxx";
    assert_null(hyq_lcm_url("tcpq://127.0.0.1:1", 0, small, sizeof small));
    assert_int_equal(strlen(small), sizeof small - 1); /* truncated, terminated */
}

static void test_default(void **unused)
{
    (void)unused;
    char err[256] = "";
    assert_int_equal(unsetenv("LCM_DEFAULT_URL"), 0);
    assert_string_equal(hyq_lcm_url(NULL, 0, err, sizeof err), HYQ_LCM_DEFAULT_URL);
    assert_string_equal(hyq_lcm_url("", 0, err, sizeof err), HYQ_LCM_DEFAULT_URL);
    assert_int_equal(setenv("LCM_DEFAULT_URL", "", 1), 0); /* empty: as if unset, like liblcm */
    assert_string_equal(hyq_lcm_url(NULL, 0, err, sizeof err), HYQ_LCM_DEFAULT_URL);
    assert_int_equal(setenv("LCM_DEFAULT_URL", "udpm://239.1.2.3:4567?ttl=0", 1), 0);
    assert_string_equal(hyq_lcm_url(NULL, 0, err, sizeof err), "udpm://239.1.2.3:4567?ttl=0");
    assert_string_equal(hyq_lcm_url("memq://", 0, err, sizeof err), "memq://"); /* given wins */
    assert_int_equal(setenv("LCM_DEFAULT_URL", "tcpq://127.0.0.1:1", 1), 0);
    assert_null(hyq_lcm_url("", 0, err, sizeof err));
    assert_non_null(strstr(err, "$LCM_DEFAULT_URL 'tcpq://127.0.0.1:1': scheme"));
    assert_int_equal(unsetenv("LCM_DEFAULT_URL"), 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_accepted),     cmocka_unit_test(test_schemes),
        cmocka_unit_test(test_udpm_syntax),  cmocka_unit_test(test_udpm_options),
        cmocka_unit_test(test_file_options), cmocka_unit_test(test_characters),
        cmocka_unit_test(test_default),
    };
    return cmocka_run_group_tests_name("lcm_url", tests, NULL, NULL);
}
