/* Per-tick cost of the gait modules: cpg_step + contact_step + 4 x reflex_step (two legs with
 * a running reflex), median of 21 runs of 20000 ticks. Prints; asserts nothing about time. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "firmware/contact.h"
#include "firmware/cpg.h"
#include "firmware/reflex.h"

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts); /* CPU time: the build machine is shared */
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

int main(void)
{
    enum { RUNS = 21, TICKS = 20000 };
    cpg_config_t cc;
    contact_config_t kc;
    reflex_config_t rc;
    cpg_default_config(&cc);
    contact_default_config(&kc);
    reflex_default_config(&rc);
    double t_cpg[RUNS], t_all[RUNS], sink = 0.0;
    for (int r = 0; r < RUNS; r++) {
        cpg_t cpg;
        contact_t con;
        reflex_t rfx[HYQ_N_LEGS];
        cpg_init(&cpg, &cc, NULL, 0);
        contact_init(&con, &kc, NULL, 0);
        for (int l = 0; l < HYQ_N_LEGS; l++) {
            reflex_init(&rfx[l], &rc, NULL, 0);
            if (l < 2) {
                reflex_start(&rfx[l], 10.0, 0.1, 2.3, 0.5, NULL, 0); /* long: stays active */
            }
        }
        cpg_in_t in = {{0}};
        cpg_out_t out;
        double t0 = now_s();
        for (int k = 0; k < TICKS; k++) {
            cpg_step(&cpg, &in, &out, 1e-3);
            sink += out.leg[k & 3].z_m;
        }
        double t1 = now_s();
        contact_in_t ci;
        memset(&ci, 0, sizeof ci);
        contact_out_t co;
        reflex_in_t ri = {0, 0.0, 0.3, 1.0, 0.05};
        reflex_out_t ro;
        for (int k = 0; k < TICKS; k++) {
            cpg_step(&cpg, &in, &out, 1e-3);
            for (int l = 0; l < HYQ_N_LEGS; l++) {
                ci.alpha_rad[l] = out.leg[l].alpha_rad;
                ci.swing[l] = out.leg[l].swing;
                ci.grf_n[l][0] = -10.0;
                ci.grf_n[l][2] = 20.0;
                ci.grf_valid[l] = 1;
            }
            contact_step(&con, &ci, &co, 1e-3);
            for (int l = 0; l < HYQ_N_LEGS; l++) {
                reflex_step(&rfx[l], &ri, &ro, 1e-3);
                sink += ro.x_m;
            }
        }
        double t2 = now_s();
        t_cpg[r] = (t1 - t0) / TICKS;
        t_all[r] = (t2 - t1) / TICKS;
    }
    qsort(t_cpg, RUNS, sizeof t_cpg[0], cmp);
    qsort(t_all, RUNS, sizeof t_all[0], cmp);
    printf("gait modules per tick (median of %d x %d): cpg_step %.0f ns; cpg + contact + 4 "
           "reflex %.0f ns (%.2f of the 5 us tick budget)  [%g]\n",
           RUNS, TICKS, 1e9 * t_cpg[RUNS / 2], 1e9 * t_all[RUNS / 2], t_all[RUNS / 2] / 5e-6,
           sink != sink ? 0.0 : 1.0);
    return 0;
}
