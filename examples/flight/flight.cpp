// The same flight program in C++ on the generated header r50.hpp and aofc::Controller directly:
// the loop, the sensor read, the step, a telemetry frame (aofc::frame::write), a checkpoint
// (aofc::Checkpoint). It prints the same line as flight.c (make examples compares them).
#include <cmath>
#include <cstdint>
#include <cstdio>

#include <aofc/aofc.hpp>
#include <aofc/frame.hpp>

#include "r50.hpp"

namespace {
constexpr std::uint32_t kTicks = 2000, kCheckpointEvery = 400;
using Controller = aofc::Controller<r50::Traits>;
using S = r50::Scalar;

Controller ctl;                                               // static storage, no heap
unsigned char frames[kTicks * aofc::frame::kBytes];           // the telemetry log
aofc::Checkpoint<r50::Traits> checkpoint;                     // the last checkpoint
double y_lag = 0;                                             // the stand-in sensor's state

void sensor_read(std::uint32_t tick, S command, S& y, r50::Traits::VecNYB& ybar) {
    const double tau = 0.2, t = tick * r50::dt;
    const double dy = (command - y_lag) / tau + 0.02 * std::sin(6.0 * t);
    y_lag += r50::dt * dy;
    y = tick == 1000 ? S(NAN) : S(y_lag);
    ybar(0) = S(dy);
}

S command_at(std::uint32_t tick) { return tick >= 200 && tick < 1200 ? S(0.17453292519943295) : S(0); }
}  // namespace

int main(int argc, char** argv) {
    if (ctl.init(r50::params()).result != aofc::Result::kOk) return std::fprintf(stderr, "flight: design refused\n"), 1;
    std::uint32_t rejected = 0, checkpoints = 0;
    std::size_t logged = 0;
    S u = 0;
    for (std::uint32_t tick = 0; tick < kTicks; ++tick) {
        S y;
        r50::Traits::VecNYB ybar;
        const S y_com = command_at(tick);
        sensor_read(tick, y_com, y, ybar);
        u = ctl.step(y_com, y, ybar);
        if (ctl.telemetry().status & aofc::kRejected) ++rejected;
        logged += aofc::frame::write(ctl, tick, frames + logged, sizeof frames - logged);
        if (tick % kCheckpointEvery == kCheckpointEvery - 1) {
            checkpoint = ctl.checkpoint();
            ++checkpoints;
        }
    }
    if (ctl.init(r50::params()).result != aofc::Result::kOk || ctl.set_state(checkpoint).result != aofc::Result::kOk)
        return 2;
    if (argc > 1) {
        std::FILE* f = std::fopen(argv[1], "wb");
        if (f == nullptr || std::fwrite(frames, 1, logged, f) != logged || std::fclose(f) != 0) return 3;
    }
    std::printf("flight: %u ticks, last u_cmd %.17g, %u rejected, %u checkpoints, %zu frame bytes\n",
                unsigned(kTicks), double(u), unsigned(rejected), unsigned(checkpoints), logged);
    return 0;
}
