// Reads a design written by aofc_rt.design.Design.save_text into aofc::Params (tests, benchmarks).
// Not part of the real-time core: it uses iostreams and is meant for the ground, not the loop.
#pragma once

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

#include <aofc/params.hpp>

namespace aofc {
namespace tools {

namespace detail {
// strtod, unlike operator>>, reads "inf" (an unbounded guard).
inline bool read_double(std::istringstream& in, double& x) {
    std::string tok;
    if (!(in >> tok)) return false;
    char* end = nullptr;
    x = std::strtod(tok.c_str(), &end);
    return end == tok.c_str() + tok.size();
}

// The shape in use (Sizes::dims_of; a filter's n_f rows of its capacity FCAP), the rest zero.
template <typename M>
bool read_matrix(std::istringstream& in, M& m, const Sizes& z, const char* shape) {
    long rows = 0, cols = 0;
    if (!(in >> rows >> cols)) return false;
    int d[2] = {0, 0};
    const int nd = z.dims_of(shape, d);
    if (nd < 1) return false;
    const long want_rows = d[0], want_cols = nd == 2 ? d[1] : 1;
    if (rows * cols != want_rows * want_cols || want_rows > m.rows() || want_cols > m.cols()) return false;
    m.setZero();
    for (Eigen::Index i = 0; i < want_rows; ++i)
        for (Eigen::Index j = 0; j < want_cols; ++j) {
            double x = 0;
            if (!read_double(in, x)) return false;
            m(i, j) = static_cast<typename M::Scalar>(x);
        }
    return true;
}
template <typename S>
bool read_scalar(std::istringstream& in, S& out) {
    long rows = 0, cols = 0;
    double x = 0;
    if (!(in >> rows >> cols) || rows * cols != 1 || !read_double(in, x)) return false;
    out = static_cast<S>(x);
    return true;
}
template <typename M>
bool M_or_S(std::istringstream& in, M& m, const Sizes& z, const char* shape) { return read_matrix(in, m, z, shape); }
inline bool M_or_S(std::istringstream& in, double& x, const Sizes&, const char*) { return read_scalar(in, x); }
inline bool M_or_S(std::istringstream& in, float& x, const Sizes&, const char*) { return read_scalar(in, x); }
// A field this instantiation does not use (the filter's, FCAP = 0): read past, not kept.
inline bool M_or_S(std::istringstream& in, Unused&, const Sizes&, const char*) {
    long rows = 0, cols = 0;
    if (!(in >> rows >> cols) || rows < 0 || cols < 0 || rows * cols > 1) return false;
    double x = 0;
    return rows * cols == 0 || read_double(in, x);
}
// Line 1 of a file, "MAGIC 1 r n_c n_ybar n1 n2 …": empty if it is one with T's dimensions, else
// what is wrong; the rest of the line stays in head.
template <class T>
std::string read_header(std::istream& f, const std::string& path, const std::string& magic, std::istringstream& head) {
    std::string line, word;
    int version = 0, r = 0, nc = 0, nyb = 0, n1 = 0, n2 = 0;
    std::getline(f, line);
    head.str(line);
    if (!(head >> word >> version >> r >> nc >> nyb >> n1 >> n2) || word != magic || version != 1)
        return path + ": not an " + magic + " file";
    if (r != T::r || nc != T::n_c || nyb != T::n_ybar || n1 != T::n1 || n2 != T::n2)
        return path + ": dimensions differ from this instantiation";
    return {};
}
}  // namespace detail

// Returns an empty string on success, else what was wrong.
template <class T>
std::string read_design(const std::string& path, Params<T>& p) {
    std::ifstream f(path);
    if (!f) return "cannot open " + path;
    std::istringstream head;
    const std::string bad = detail::read_header<T>(f, path, "aofc-design", head);
    if (!bad.empty()) return bad;
    std::string line;
    int seen = 0, fields = 0;
#define AOFC_COUNT(name, kind, type, shape, doc) ++fields;
    AOFC_PARAMS(AOFC_COUNT)
#undef AOFC_COUNT
    while (std::getline(f, line)) {
        std::istringstream in(line);
        std::string name;
        if (!(in >> name)) continue;
        bool ok = false, known = false;
        double x = 0;
#define AOFC_READ_real(n, shape) ok = p.filter_order >= 0 && p.filter_order <= T::fcap && detail::M_or_S(in, p.n, p.param_sizes(), shape);
#define AOFC_READ_bound(n, shape) ok = detail::M_or_S(in, p.n, p.param_sizes(), shape);
#define AOFC_READ_count(n, shape) \
    ok = detail::read_scalar(in, x) && x == static_cast<double>(static_cast<int>(x)); \
    p.n = count_cast<decltype(p.n)>(static_cast<int>(x));
#define AOFC_READ_flag(n, shape) \
    ok = detail::read_scalar(in, x) && (x == 0.0 || x == 1.0); \
    p.n = x == 1.0;
#define AOFC_READ(n, kind, type, shape, doc) \
    if (!known && name == #n) {              \
        known = true;                        \
        AOFC_READ_##kind(n, shape)           \
    }
        AOFC_PARAMS(AOFC_READ)
#undef AOFC_READ
#undef AOFC_READ_real
#undef AOFC_READ_bound
#undef AOFC_READ_count
#undef AOFC_READ_flag
        if (!ok) return path + ": bad or unknown field " + name;
        if (name == "filter_order" && (p.filter_order < 0 || p.filter_order > T::fcap))
            return path + ": filter_order exceeds this instantiation's capacity FCAP";
        ++seen;
    }
    if (seen != fields) return path + ": expected " + std::to_string(fields) + " fields, read " + std::to_string(seen);
    return {};
}

}  // namespace tools
}  // namespace aofc
