/* hyq-trial: one closed-loop trial, controller and sim rig in lockstep in one process. The
 * options (trial_opts.c), the run (trial_run.c: hyqctl's loop against the ODE HyQ through the
 * HAL mem backend, or memq:// LCM with --log), the report (trial_report.c: the last stdout line,
 * one JSON object with the grading; see --help). */
#include <stdio.h>

#include "tools/trial/trial.h"

int main(int argc, char **argv)
{
    static trial_setup_t t;
    static trial_result_t r;
    int status = 0;
    if (!trial_setup(argc, argv, HYQ_VERSION, &t, &status)) {
        return status;
    }
    int rc = trial_run(&t, &r);
    if (rc != 0) {
        return rc;
    }
    if (trial_report(&t, &r, stdout) != 0) {
        return 1;
    }
    return r.start_refused ? 1 : 0;
}
