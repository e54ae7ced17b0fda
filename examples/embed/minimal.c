/* The smallest complete libimp host, in C (docs/embedding.md shows it whole): it loads a
 * script, binds the Panda's seven arm joints, and ticks the controller at 1 kHz against a
 * "robot" that stands still at its start pose, until the task ends.
 *
 *   cc -std=c11 minimal.c -I include -L target/release -limp -o minimal
 *   ./minimal tasks/panda_wipe.imp
 */
#include <imp.h>
#include <stdio.h>

int main(int argc, char **argv) {
    ImpProgram *program = NULL;
    if (argc < 2 || imp_program_load(argv[1], NULL, &program) != IMP_OK) {
        fprintf(stderr, "%s\n", imp_last_error()); /* the diagnostics, as `imp check` prints them */
        return 2;
    }
    const char *joints[7] = {"panda_joint1", "panda_joint2", "panda_joint3", "panda_joint4",
                             "panda_joint5", "panda_joint6", "panda_joint7"};
    ImpController *ctrl = NULL;
    if (imp_controller_new(program, joints, 7, &ctrl) != IMP_OK) {
        fprintf(stderr, "%s\n", imp_last_error());
        return 2;
    }
    double q[7] = {0, -0.785, 0, -2.356, 0, 1.571, 0.785}, qd[7] = {0}, tau[7];
    double wrench[6] = {0}; /* the wrist sensor: the world's force and torque on the tip */
    imp_controller_start(ctrl, 0.0, q, 7);
    ImpStatus status = IMP_RUNNING;
    int phase = 0;
    long k;
    for (k = 0; status == IMP_RUNNING || status == IMP_SAFE_STOP; ++k) {
        /* read q, qd (and the wrench) from the robot here */
        status = imp_controller_tick(ctrl, k * 1e-3, q, qd, 7, wrench, 1, tau, &phase);
        if (status < 0) {
            fprintf(stderr, "tick %ld: %s\n", k, imp_last_error());
            return 1;
        }
        /* send tau to the robot here */
        if (k == 3500) wrench[2] = 6.0; /* the table pushes back: the press ends */
    }
    printf("status %d after %ld ticks, last phase %s\n", status, k,
           imp_controller_phase_name(ctrl, phase));
    imp_controller_free(ctrl);
    imp_program_free(program);
    return status == IMP_SUCCEEDED ? 0 : 1;
}
