// A flight program's side of the checkpoint file test (checkpoint_files.py): restores a checkpoint
// that Python wrote, steps recorded samples, and writes its commands and its own checkpoint.
//   checkpoint_replay DESIGN CHECKPOINT_IN SAMPLES OUT_COMMANDS CHECKPOINT_OUT
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

#include <aofc/aofc.hpp>
#include <checkpoint_file.hpp>
#include <design_file.hpp>

using R50 = aofc::Traits<3, 0, 1, 5, 5>;

int main(int argc, char** argv) {
    if (argc != 6) {
        std::fprintf(stderr, "usage: %s DESIGN CHECKPOINT_IN SAMPLES OUT_COMMANDS CHECKPOINT_OUT\n", argv[0]);
        return 2;
    }
    static aofc::Params<R50> p;
    static aofc::Controller<R50> c;
    static aofc::Checkpoint<R50> cp;
    std::string err = aofc::tools::read_design(argv[1], p);
    if (err.empty() && c.init(p).result != aofc::Result::kOk) err = "init refused the design";
    if (err.empty()) err = aofc::tools::read_checkpoint(argv[2], cp);
    if (!err.empty()) {
        std::fprintf(stderr, "%s\n", err.c_str());
        return 1;
    }
    const aofc::ParamCheck r = c.set_state(cp);
    if (r.result != aofc::Result::kOk) {
        std::fprintf(stderr, "set_state: %s: %s\n", r.field, r.condition);
        return 1;
    }
    std::ifstream samples(argv[3]);
    std::ofstream out(argv[4]);
    std::string line;
    char buf[48];
    while (std::getline(samples, line)) {
        std::istringstream in(line);
        double y_com = 0, y = 0, q = 0;
        if (!aofc::tools::detail::read_double(in, y_com) || !aofc::tools::detail::read_double(in, y) ||
            !aofc::tools::detail::read_double(in, q))
            return 1;
        R50::VecNYB ybar;
        ybar(0) = q;
        const double u = c.step(y_com, y, ybar);
        std::snprintf(buf, sizeof buf, "%.17g %u", u, static_cast<unsigned>(c.telemetry().status));
        out << buf << '\n';
    }
    err = aofc::tools::write_checkpoint(argv[5], c.checkpoint());
    if (!err.empty()) {
        std::fprintf(stderr, "%s\n", err.c_str());
        return 1;
    }
    return 0;
}
