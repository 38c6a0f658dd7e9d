// The C++ side of the differential test of the text readers (text_reader_files.py): what
// cpp/tools makes of each file, one line per file, "FILE<TAB>STAGE<TAB>MESSAGE" (STAGE ok, read,
// init or set_state; an init or set_state refusal as "FILE:LINE: field: condition", LINE the
// field's line in the file, else 1).
//   text_readers design FILE...                  read_design, then Controller::init
//   text_readers checkpoint DESIGN FILE...       read_checkpoint, then set_state on DESIGN
//   text_readers write-checkpoint DESIGN OUT     write_checkpoint of a controller that flew 50 steps
#include <cstdio>
#include <cstring>
#include <string>

#include <aofc/aofc.hpp>
#include <checkpoint_file.hpp>
#include <design_file.hpp>

using R50 = aofc::Traits<3, 0, 1, 5, 5>;

namespace {
aofc::Params<R50> g_p;
aofc::Controller<R50> g_c;
aofc::Checkpoint<R50> g_cp;

// The line of `field` in a file whose entries follow `names`, else the header's.
int line_of(const char* field, const char* const* names, int count) {
    for (int i = 0; i < count; ++i)
        if (std::strcmp(field, names[i]) == 0) return i + 2;
    return 1;
}
const char* const kParams[] = {
#define AOFC_NAME(name, kind, type, shape, doc) #name,
    AOFC_PARAMS(AOFC_NAME)
#undef AOFC_NAME
};
const char* const kState[] = {
#define AOFC_NAME(name, type, shape, doc) #name,
    AOFC_CHECKPOINT(AOFC_NAME)
#undef AOFC_NAME
};
constexpr int kNParams = static_cast<int>(sizeof kParams / sizeof kParams[0]);
constexpr int kNState = static_cast<int>(sizeof kState / sizeof kState[0]);

void say(const char* file, const char* stage, const std::string& message) {
    std::printf("%s\t%s\t", file, stage);
    std::fwrite(message.data(), 1, message.size(), stdout);  // all of it: a word may hold a NUL
    std::printf("\n");
}
void refused(const char* file, const char* stage, const aofc::ParamCheck& r, const char* const* names, int count) {
    say(file, stage, std::string(file) + ":" + std::to_string(line_of(r.field, names, count)) + ": " + r.field + ": " + r.condition);
}
bool load_design(const char* path) {
    const std::string err = aofc::tools::read_design(path, g_p);
    if (!err.empty() || g_c.init(g_p).result != aofc::Result::kOk) {
        std::fprintf(stderr, "%s: %s\n", path, err.empty() ? "init refused the design" : err.c_str());
        return false;
    }
    return true;
}
}  // namespace

int main(int argc, char** argv) {
    const std::string mode = argc > 1 ? argv[1] : "";
    if (mode == "design") {
        for (int i = 2; i < argc; ++i) {
            const std::string err = aofc::tools::read_design(argv[i], g_p);
            if (!err.empty()) {
                say(argv[i], "read", err);
                continue;
            }
            const aofc::ParamCheck r = g_c.init(g_p);
            if (r.result != aofc::Result::kOk)
                refused(argv[i], "init", r, kParams, kNParams);
            else
                say(argv[i], "ok", "");
        }
        return 0;
    }
    if (mode == "checkpoint" && argc > 2) {
        if (!load_design(argv[2])) return 1;
        for (int i = 3; i < argc; ++i) {
            const std::string err = aofc::tools::read_checkpoint(argv[i], g_cp);
            if (!err.empty()) {
                say(argv[i], "read", err);
                continue;
            }
            g_c.reset();
            const aofc::ParamCheck r = g_c.set_state(g_cp);
            if (r.result != aofc::Result::kOk)
                refused(argv[i], "set_state", r, kState, kNState);
            else
                say(argv[i], "ok", "");
        }
        return 0;
    }
    if (mode == "write-checkpoint" && argc == 4) {
        if (!load_design(argv[2])) return 1;
        R50::VecNYB ybar;
        for (int k = 0; k < 50; ++k) {
            ybar(0) = 0.01 * k;
            g_c.step(0.1, 0.001 * k, ybar);
        }
        const std::string err = aofc::tools::write_checkpoint(argv[3], g_c.checkpoint());
        if (!err.empty()) {
            std::fprintf(stderr, "%s\n", err.c_str());
            return 1;
        }
        return 0;
    }
    std::fprintf(stderr, "usage: %s design FILE... | checkpoint DESIGN FILE... | write-checkpoint DESIGN OUT\n", argv[0]);
    return 2;
}
