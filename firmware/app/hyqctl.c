/* hyqctl: the controller binary. Until the closed loop lands, it checks the robot description
 * and the LCM types it links, and says so; see the Closed loop issue for the real loop. */
#include <stdio.h>
#include <string.h>

#include "firmware/hyq_model.h"
#include "hyq_robot_state_t.h"

int main(int argc, char **argv)
{
    if (argc > 1 && strcmp(argv[1], "--help") == 0) {
        puts("usage: hyqctl --hal URL [--config FILE] (control loop: not built yet)");
        return 0;
    }
    hyq_robot_state_t s = {0};
    printf("hyqctl: %d joints (%s..%s), state message %d bytes; control loop not built yet\n",
           HYQ_N_JOINTS, hyq_joint_name(0), hyq_joint_name(HYQ_N_JOINTS - 1),
           hyq_robot_state_t_encoded_size(&s));
    return 0;
}
