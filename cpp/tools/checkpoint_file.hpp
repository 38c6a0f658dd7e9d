// Checkpoint text files, the format aofc_rt.checkpoint writes and reads: a flight program restores
// a checkpoint Python wrote, and Python one that a flight program wrote. For the ground, not the
// loop: iostreams and strings.
//
// Line 1: aofc-checkpoint 1 r n_c n_ybar n1 n2 nn_spacing act_delay
// Then one line per AOFC_CHECKPOINT entry, in order: name rows cols values… (row-major, %.17g).
#pragma once

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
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

template <typename M>
bool read_entry(std::istringstream& in, M& m, const int dims[2], int ndim) {
    long rows = 0, cols = 0;
    if (!(in >> rows >> cols)) return false;
    const long want_rows = ndim == 0 ? 1 : dims[0], want_cols = ndim == 2 ? dims[1] : 1;
    if (rows != want_rows || cols != want_cols) return false;
    m.setZero();
    for (long i = 0; i < rows; ++i)
        for (long j = 0; j < cols; ++j) {
            double x = 0;
            if (!read_double(in, x)) return false;
            if (ndim == 2)
                m(i, j) = static_cast<typename M::Scalar>(x);
            else
                m(i) = static_cast<typename M::Scalar>(x);
        }
    return true;
}

// Scalars (Checkpoint's Scalar entries) and Eigen entries under one name for the macros.
template <typename M>
void write_entry_any(std::ostream& out, const char* name, const M& m, const int dims[2], int ndim) {
    write_entry(out, name, m, dims, ndim);
}
inline void write_entry_any(std::ostream& out, const char* name, double x, const int*, int) { write_scalar_entry(out, name, x); }
inline void write_entry_any(std::ostream& out, const char* name, float x, const int*, int) { write_scalar_entry(out, name, x); }
template <typename M>
bool read_entry_any(std::istringstream& in, M& m, const int dims[2], int ndim) { return read_entry(in, m, dims, ndim); }
inline bool read_entry_any(std::istringstream& in, double& x, const int*, int) { return read_scalar(in, x); }
inline bool read_entry_any(std::istringstream& in, float& x, const int*, int) { return read_scalar(in, x); }
}  // namespace detail

// Returns an empty string on success, else what was wrong.
template <class T>
std::string write_checkpoint(const std::string& path, const Checkpoint<T>& c) {
    std::ofstream f(path);
    if (!f) return "cannot write " + path;
    f << "aofc-checkpoint 1 " << T::r << ' ' << T::n_c << ' ' << T::n_ybar << ' ' << T::n1 << ' ' << T::n2 << ' '
      << c.nn_spacing << ' ' << c.act_delay;
    if (c.filter_order > 0) f << ' ' << c.filter_order;  // a 10th word only with a filter
    f << '\n';
    const Sizes z = c.sizes();
    int dims[2] = {0, 0};
#define AOFC_WRITE_ENTRY(name, type, shape, doc) \
    detail::write_entry_any(f, #name, c.name, dims, z.dims_of(shape, dims));
    AOFC_CHECKPOINT(AOFC_WRITE_ENTRY)
#undef AOFC_WRITE_ENTRY
    return f ? std::string() : "write failed: " + path;
}

template <class T>
std::string read_checkpoint(const std::string& path, Checkpoint<T>& c) {
    std::ifstream f(path);
    if (!f) return "cannot open " + path;
    std::istringstream head;
    const std::string bad = detail::read_header<T>(f, path, "aofc-checkpoint", head);
    if (!bad.empty()) return bad;
    if (!(head >> c.nn_spacing >> c.act_delay)) return path + ": no nn_spacing and act_delay in its header";
    c.filter_order = 0;
    std::string word;
    if (head >> word) {  // optional: the filter's order, a whole number and the last word
        char* end = nullptr;
        const long n = std::strtol(word.c_str(), &end, 10);
        if (end != word.c_str() + word.size() || n < 0 || n > T::fcap || (head >> word))
            return path + ": bad filter order in its header";
        c.filter_order = static_cast<int>(n);
    }
    std::string line;
    if (c.nn_spacing < 1 || c.nn_spacing > T::hcap || c.len_v_hist() > T::hcap || c.len_y_hist() > T::hcap || c.act_delay < 0 ||
        c.act_delay > T::dcap || c.filter_order < 0 || c.filter_order > T::fcap)
        return path + ": history lengths or filter order beyond this instantiation's capacity";
    const Sizes z = c.sizes();
    int dims[2] = {0, 0};
#define AOFC_READ_ENTRY(name, type, shape, doc)                                                  \
    {                                                                                            \
        std::string n;                                                                           \
        if (!std::getline(f, line)) return path + ": missing " #name;                           \
        std::istringstream in(line);                                                             \
        if (!(in >> n) || n != #name || !detail::read_entry_any(in, c.name, dims, z.dims_of(shape, dims))) \
            return path + ": bad entry " #name;                                                  \
    }
    AOFC_CHECKPOINT(AOFC_READ_ENTRY)
#undef AOFC_READ_ENTRY
    return {};
}

}  // namespace tools
}  // namespace aofc
