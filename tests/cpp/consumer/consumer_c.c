/* A C program on the generated C API: init, steps, a rejected sample, a frame, save and restore. */
#include <math.h>
#include <stdio.h>

#include "r50.h"

static r50_t ctl;

int main(void) {
    r50_real ybar[r50_N_YBAR] = {0.0};
    r50_checkpoint_t ck;
    unsigned char frame[r50_FRAME_BYTES];
    r50_real u = 0.0, u_saved;
    int k;
    if (r50_init(&ctl) != r50_OK) return 1;
    for (k = 0; k < 200; ++k) u = r50_step(&ctl, 0.1, 0.0, ybar);
    if (!(u != 0.0) || r50_status(&ctl) != r50_STATUS_OK) return 2;
    if (r50_save(&ctl, &ck) != r50_OK || ck.nn_spacing != r50_NN_SPACING) return 3;
    u_saved = r50_step(&ctl, 0.1, 0.0, ybar);
    if (r50_step(&ctl, NAN, 0.0, ybar) != u_saved || !(r50_status(&ctl) & r50_STATUS_BAD_Y_COM)) return 4;
    if (r50_frame(&ctl, 7u, frame, sizeof frame) != r50_FRAME_BYTES || frame[0] != 'A') return 5;
    if (r50_restore(&ctl, &ck) != r50_OK || r50_step(&ctl, 0.1, 0.0, ybar) != u_saved) return 6;
    ck.nn_on = 0.5;
    if (r50_restore(&ctl, &ck) != r50_E_OUT_OF_RANGE) return 7;
    printf("consumer_c: u = %.17g after 200 steps at %g Hz\n", u, 1.0 / r50_DT);
    return 0;
}
