/* A flight program's shape around the generated C API (r50.h from aofc_rt.export): a fixed-rate
   loop, a sensor read, the step, a telemetry frame into a log, a checkpoint into a buffer. Every
   object is static (no heap, no stack arrays of note); nothing here depends on the design but
   its name.

   On a flight computer the loop body runs from the timer interrupt at r50_DT and the frames go to
   a downlink; here the timer is simulated and the log is written to a file at the end
   (aofc_rt.telemetry.decode reads it). The sensor is a stand-in: y follows the command through a
   first-order lag with a deterministic disturbance, so the loop is open (aofc_rt.sim flies
   closed loops); at one tick the sensor returns NaN, which the controller rejects. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "r50.h"

#define TICKS 2000u                 /* 10 s at 200 Hz */
#define CHECKPOINT_EVERY 400u       /* ticks between checkpoints */

static r50_t ctl;                                       /* the controller's storage */
static unsigned char frames[TICKS * r50_FRAME_BYTES];   /* the telemetry log */
static r50_checkpoint_t checkpoint;                     /* the last checkpoint ("non-volatile") */
static double y_lag;                                    /* the stand-in sensor's state */

/* The sensor driver: y [rad] and ybar (its derivative), NaN at one tick (a glitch). */
static void sensor_read(uint32_t tick, r50_real command, r50_real *y, r50_real ybar[r50_N_YBAR]) {
    const double tau = 0.2, t = tick * r50_DT;
    const double dy = (command - y_lag) / tau + 0.02 * sin(6.0 * t);
    y_lag += r50_DT * dy;
    *y = tick == 1000u ? (r50_real)NAN : (r50_real)y_lag;
    ybar[0] = (r50_real)dy;
}

/* The command: 10 degrees at 1 s, back to 0 at 6 s. */
static r50_real command_at(uint32_t tick) { return tick >= 200u && tick < 1200u ? (r50_real)0.17453292519943295 : 0; }

int main(int argc, char **argv) {
    uint32_t tick, rejected = 0, checkpoints = 0;
    r50_real u = 0;
    size_t logged = 0;
    if (r50_init(&ctl) != r50_OK) {
        fprintf(stderr, "flight: design refused\n");
        return 1;
    }
    for (tick = 0; tick < TICKS; ++tick) {  /* wait_for_timer() on a target */
        r50_real y, ybar[r50_N_YBAR];
        const r50_real y_com = command_at(tick);
        sensor_read(tick, y_com, &y, ybar);
        u = r50_step(&ctl, y_com, y, ybar);  /* then: actuator_write(u) */
        if (r50_status(&ctl) & r50_STATUS_REJECTED) ++rejected;
        logged += r50_frame(&ctl, tick, frames + logged, sizeof frames - logged);
        if (tick % CHECKPOINT_EVERY == CHECKPOINT_EVERY - 1u && r50_save(&ctl, &checkpoint) == r50_OK) ++checkpoints;
    }
    /* A restart from the last checkpoint (a warm reboot): the controller continues where it was. */
    if (r50_init(&ctl) != r50_OK || r50_restore(&ctl, &checkpoint) != r50_OK) return 2;
    if (argc > 1) {
        FILE *f = fopen(argv[1], "wb");
        if (f == NULL || fwrite(frames, 1, logged, f) != logged || fclose(f) != 0) return 3;
    }
    printf("flight: %u ticks, last u_cmd %.17g, %u rejected, %u checkpoints, %zu frame bytes\n", (unsigned)TICKS,
           (double)u, (unsigned)rejected, (unsigned)checkpoints, logged);
    return 0;
}
