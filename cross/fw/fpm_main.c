/* Footprint images of the C API of several channels, as fp_main.c's for one: the same startup and
 * a loop on volatile inputs, without the controllers (FP_VARIANT 0), with NAME_init + NAME_step (1),
 * and with every function fp_main.c's variant 2 calls and one checkpoint buffer (2). */
#include <stdint.h>

#include "replay_multi.h"

#define N_CH API(N_CHANNELS)
#define N_YB (API(N_YBAR) > 0 ? API(N_YBAR) : 1)

static volatile cross_real in[2 * N_CH + N_YB];
static volatile cross_real out;
static volatile uint32_t word;

#if FP_VARIANT >= 1
static API(t) controller;
#endif
#if FP_VARIANT >= 2
static API(checkpoint_t) checkpoint;
static API(telemetry_t) tel;
#endif

int main(void) {
#if FP_VARIANT >= 1
    int failed;
    if (API(init)(&controller, &failed) != 0) return 1;
#endif
    for (int k = 0; k < 4; ++k) {
        cross_real y_com[N_CH], y[N_CH], yb[N_YB], u[N_CH];
        for (int i = 0; i < N_CH; ++i) {
            y_com[i] = in[i];
            y[i] = in[N_CH + i];
        }
        for (int i = 0; i < N_YB; ++i) yb[i] = in[2 * N_CH + i];
#if FP_VARIANT >= 1
        API(step)(&controller, y_com, y, yb, u);
#else
        for (int i = 0; i < N_CH; ++i) u[i] = y_com[i] + y[i] + yb[0];
#endif
        out = u[0] + u[N_CH - 1];
#if FP_VARIANT >= 2
        const int channel = (int)(word % (uint32_t)N_CH);
        word = API(status)(&controller, channel);
        API(telemetry)(&controller, channel, &tel);
        out = tel.u_cmd;
        API(engage)(&controller, -1, (int)word & 1);
        word = (uint32_t)API(save)(&controller, &checkpoint);
        word = (uint32_t)API(restore)(&controller, &checkpoint);
        if (word == 7u) API(reset)(&controller);
#endif
    }
    return (int)word;
}
