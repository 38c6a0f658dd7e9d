/* cross/replay.c on a hosted target: replay TRACE OUT writes the output records to OUT.
 * -DCROSS_REPLAY='"replay_multi.h"': cross/replay_multi.c, the same interface for several channels. */
#include <stdio.h>
#include <stdlib.h>

#ifdef CROSS_REPLAY
#include CROSS_REPLAY
#else
#include "replay.h"
#endif

static void to_file(void *ctx, uint32_t index, const uint8_t *rec, uint32_t nbytes) {
    (void)index;
    if (fwrite(rec, 1, nbytes, (FILE *)ctx) != nbytes) exit(3);
}

static API(t) controller; /* caller-owned storage, as in flight software */

int main(int argc, char **argv) {
    if (argc != 3) {
        fprintf(stderr, "usage: %s TRACE OUT\n", argv[0]);
        return 2;
    }
    FILE *f = fopen(argv[1], "rb");
    if (!f) {
        perror(argv[1]);
        return 2;
    }
    fseek(f, 0, SEEK_END);
    const long len = ftell(f);
    fseek(f, 0, SEEK_SET);
    uint8_t *trace = malloc((size_t)len); /* the replay program's input; the controller has no heap */
    if (!trace || fread(trace, 1, (size_t)len, f) != (size_t)len) return 2;
    fclose(f);
    const int32_t n = cross_trace_records(trace, (size_t)len);
    if (n < 0) {
        fprintf(stderr, "%s: not a trace for this build (scalar, channels, n_ybar)\n", argv[1]);
        return 2;
    }
    FILE *out = fopen(argv[2], "wb");
    if (!out) {
        perror(argv[2]);
        return 2;
    }
    uint8_t header[24];
    cross_output_header((uint32_t)n, header);
    fwrite(header, 1, sizeof header, out);
    const int32_t done = cross_replay(&controller, trace, (size_t)len, to_file, out);
    if (fclose(out) != 0 || done != n) {
        fprintf(stderr, "%s: replay failed (%d)\n", argv[1], (int)done);
        return 1;
    }
    free(trace);
    return 0;
}
