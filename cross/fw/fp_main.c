/* Footprint images: the same startup and a loop on volatile inputs, without the controller
 * (FP_VARIANT 0), with NAME_init + NAME_step (1), and with every function of the C API and one
 * checkpoint buffer (2). cross/footprint.py takes the differences of their sections. */
#include <stdint.h>

#include "replay.h"

static volatile cross_real in[2 + API(N_YBAR)];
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
    if (API(init)(&controller) != 0) return 1;
#endif
    for (int k = 0; k < 4; ++k) {
        cross_real yb[API(N_YBAR) > 0 ? API(N_YBAR) : 1];
        for (int i = 0; i < API(N_YBAR); ++i) yb[i] = in[2 + i];
#if FP_VARIANT >= 1
        out = API(step)(&controller, in[0], in[1], yb);
#else
        out = in[0] + in[1] + yb[0];
#endif
#if FP_VARIANT >= 2
        word = API(status)(&controller);
        API(telemetry)(&controller, &tel);
        out = tel.u_cmd;
        API(engage)(&controller, (int)word & 1);
        word = (uint32_t)API(save)(&controller, &checkpoint);
        word = (uint32_t)API(restore)(&controller, &checkpoint);
        if (word == 7u) API(reset)(&controller);
#endif
    }
    return (int)word;
}
