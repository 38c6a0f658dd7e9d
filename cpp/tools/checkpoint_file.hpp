// Checkpoint text files, the format aofc_rt.checkpoint writes and reads: a flight program restores
// a checkpoint Python wrote, and Python one that a flight program wrote. For the ground, not the
// loop: iostreams and strings.
//
// Line 1: aofc-checkpoint 1 r n_c n_ybar n1 n2 nn_spacing act_delay [filter_order]
// Then one line per AOFC_CHECKPOINT entry, in order: name rows cols values… (row-major, %.17g).
// The reader's rules and messages are aofc_rt.checkpoint's (tests/cpp/text_reader_files.py).
#pragma once

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <string>

#include <aofc/state.hpp>

#include "design_file.hpp"

namespace aofc {
namespace tools {

namespace detail {
template <typename M>
void write_entry(std::ostream& out, const char* name, const M& m, const int dims[2], int ndim) {
    const int rows = ndim == 0 ? 1 : dims[0], cols = ndim == 2 ? dims[1] : 1;
    out << name << ' ' << rows << ' ' << cols;
    char buf[32];
    for (int i = 0; i < rows; ++i)
        for (int j = 0; j < cols; ++j) {
            std::snprintf(buf, sizeof buf, "%.17g", static_cast<double>(ndim == 2 ? m(i, j) : m(i)));
            out << ' ' << buf;
        }
    out << '\n';
}

template <typename S>
void write_scalar_entry(std::ostream& out, const char* name, S x) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.17g", static_cast<double>(x));
    out << name << " 1 1 " << buf << '\n';
}

// Scalars (Checkpoint's Scalar entries) and Eigen entries under one name for the macros.
template <typename M>
void write_entry_any(std::ostream& out, const char* name, const M& m, const int dims[2], int ndim) {
    write_entry(out, name, m, dims, ndim);
}
inline void write_entry_any(std::ostream& out, const char* name, double x, const int*, int) { write_scalar_entry(out, name, x); }
inline void write_entry_any(std::ostream& out, const char* name, float x, const int*, int) { write_scalar_entry(out, name, x); }
}  // namespace detail

// Returns an empty string on success, else what was wrong: a write, the flush or the close that
// fails (a full disk) is reported, never a file that only looks written.
template <class T>
std::string write_checkpoint(const std::string& path, const Checkpoint<T>& c) {
    std::ofstream f(path, std::ios::binary | std::ios::trunc);
    if (!f) return "cannot write " + path;
    f << "aofc-checkpoint 1 " << T::r << ' ' << T::n_c << ' ' << T::n_ybar << ' ' << T::n1 << ' ' << T::n2 << ' '
      << c.nn_spacing << ' ' << c.act_delay;
    if (c.filter_order > 0) f << ' ' << c.filter_order;  // a 10th word only with a filter
    f << '\n';
    const Sizes z = c.sizes();
    int dims[2] = {0, 0};
#define AOFC_WRITE_ENTRY(name, type, shape, doc) \
    if (f) detail::write_entry_any(f, #name, c.name, dims, z.dims_of(shape, dims));
    AOFC_CHECKPOINT(AOFC_WRITE_ENTRY)
#undef AOFC_WRITE_ENTRY
    if (f) f.flush();
    const bool written = static_cast<bool>(f);
    f.close();  // the last buffer goes to the file here: its failure sets failbit
    return written && !f.fail() ? std::string() : "write failed: " + path;
}

// Returns an empty string on success, else "FILE:LINE: FIELD: what is wrong"; c is left as it was
// unless the whole file reads. Each entry must appear once, in the core's order (AOFC_CHECKPOINT).
template <class T>
std::string read_checkpoint(const std::string& path, Checkpoint<T>& c) {
    using detail::at;
    std::ifstream f(path, std::ios::binary);
    if (!f) return path + ": cannot be opened";
    std::string text;
    if (!std::getline(f, text)) return at(path, 1, "header", "missing: the file is empty");
    const std::vector<std::string> head = detail::words_of(text);
    if (head.size() < 2 || head[0] != "aofc-checkpoint")
        return at(path, 1, "header", "not an aofc-checkpoint file (line 1 must start with 'aofc-checkpoint 1')");
    if (head[1] != "1") return at(path, 1, "header", "version " + detail::quoted(head[1]) + ", this reader knows version 1");
    if (head.size() != 9 && head.size() != 10)
        return at(path, 1, "header", "expected 'aofc-checkpoint 1 r n_c n_ybar n1 n2 nn_spacing act_delay [filter_order]', got " +
                                         std::to_string(head.size() - 2) + " values after the version");
    const char* header_names[8] = {"r", "n_c", "n_ybar", "n1", "n2", "nn_spacing", "act_delay", "filter_order"};
    long long d[8] = {0, 0, 0, 0, 0, 0, 0, 0};
    for (std::size_t i = 0; i + 2 < head.size(); ++i) {
        const std::string bad = detail::header_word(path, header_names[i], head[i + 2], d[i]);
        if (!bad.empty()) return bad;
    }
    std::string bad = detail::header_dims(path, d);
    if (bad.empty()) bad = detail::header_instantiation<T>(path, d);
    if (!bad.empty()) return bad;
    // Capacities before anything is sized by them, as Params::validate bounds a design's.
    const auto q = std::make_unique<Checkpoint<T>>();
    q->nn_spacing = static_cast<int>(d[5]);
    q->act_delay = static_cast<int>(d[6]);
    q->filter_order = static_cast<int>(d[7]);
    if (q->nn_spacing < 1) return at(path, 1, "nn_spacing", "must be >= 1");
    if (q->nn_spacing > T::hcap || q->len_v_hist() > T::hcap || q->len_y_hist() > T::hcap)
        return at(path, 1, "nn_spacing", "NN history exceeds the compiled capacity HCAP");
    if (q->act_delay > T::dcap) return at(path, 1, "act_delay", "exceeds the compiled capacity DCAP");
    if (q->filter_order > T::fcap) return at(path, 1, "filter_order", "exceeds the compiled capacity FCAP");
    const Sizes z = q->sizes();
    const char* const names[] = {
#define AOFC_TOOLS_NAME_(name, type, shape, doc) #name,
        AOFC_CHECKPOINT(AOFC_TOOLS_NAME_)
#undef AOFC_TOOLS_NAME_
    };
    const int count = static_cast<int>(sizeof names / sizeof names[0]);
    int index = 0;
#define AOFC_READ_ENTRY(name, type, shape, doc)                                                                     \
    if (bad.empty()) {                                                                                              \
        bad = detail::read_line(f, path, index + 2, names, count, index, q->name, detail::Kind::any, z, shape);     \
        ++index;                                                                                                    \
    }
    AOFC_CHECKPOINT(AOFC_READ_ENTRY)
#undef AOFC_READ_ENTRY
    if (bad.empty()) bad = detail::read_end(f, path, count + 2);
    if (bad.empty()) c = *q;
    return bad;
}

}  // namespace tools
}  // namespace aofc
