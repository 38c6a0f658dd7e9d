/* A C translation unit that calls every function of the generated C API (r50.h from
   aofc_rt.export), for the MISRA C:2012 check of tests/lint/static_checks.sh: NAME.h and the
   code a flight program writes against it, without the stdio a host program adds
   (examples/flight/flight.c). docs/deviations.md: what is checked, the deviations. */
#include <stddef.h>
#include <stdint.h>

#include "r50.h"

int main(void) {
    static r50_t ctl;                   /* the controller's storage: static, no heap */
    int failed = 0;
    if (r50_init(&ctl) != r50_OK) {
        failed = 1;
    } else {
        static r50_checkpoint_t ck;     /* a checkpoint */
        static unsigned char frame[r50_FRAME_BYTES];
        r50_telemetry_t t;
        r50_real ybar[r50_N_YBAR] = {0.0};
        const r50_real u = r50_step(&ctl, 0.1, 0.0, ybar);
        const uint32_t s = r50_status(&ctl);
        size_t n;
        r50_telemetry(&ctl, &t);
        if ((s & r50_STATUS_REJECTED) != 0u) {
            failed = 2;
        }
        if ((t.u_cmd != u) || (t.status != s)) {
            failed = 3;
        }
        if (r50_save(&ctl, &ck) != r50_OK) {
            failed = 4;
        }
        r50_engage(&ctl, 0);
        r50_reset(&ctl);
        if (r50_restore(&ctl, &ck) != r50_OK) {
            failed = 5;
        }
        n = r50_frame(&ctl, 1u, frame, sizeof frame);
        if (n != (size_t)r50_FRAME_BYTES) {
            failed = 6;
        }
    }
    return failed;
}
