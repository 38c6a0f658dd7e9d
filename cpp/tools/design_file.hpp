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

template <typename M>
bool read_matrix(std::istringstream& in, M& m) {
    long rows = 0, cols = 0;
    if (!(in >> rows >> cols)) return false;
    const long want_rows = M::ColsAtCompileTime == 1 ? m.size() : m.rows();
    const long want_cols = M::ColsAtCompileTime == 1 ? 1 : m.cols();
    if (rows * cols != want_rows * want_cols) return false;
    for (Eigen::Index i = 0; i < m.rows(); ++i)
        for (Eigen::Index j = 0; j < m.cols(); ++j) {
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
}  // namespace detail

// Returns an empty string on success, else what was wrong.
template <class T>
std::string read_design(const std::string& path, Params<T>& p) {
    std::ifstream f(path);
    if (!f) return "cannot open " + path;
    std::string line, magic;
    int version = 0, r = 0, nc = 0, nyb = 0, n1 = 0, n2 = 0;
    std::getline(f, line);
    std::istringstream head(line);
    if (!(head >> magic >> version >> r >> nc >> nyb >> n1 >> n2) || magic != "aofc-design" || version != 1)
        return path + ": not an aofc-design file";
    if (r != T::r || nc != T::n_c || nyb != T::n_ybar || n1 != T::n1 || n2 != T::n2)
        return path + ": dimensions differ from this instantiation";
    int seen = 0;
    while (std::getline(f, line)) {
        std::istringstream in(line);
        std::string name;
        if (!(in >> name)) continue;
        bool ok = false;
        double x = 0;
#define AOFC_M(n) else if (name == #n) ok = detail::read_matrix(in, p.n);
#define AOFC_S(n) else if (name == #n) ok = detail::read_scalar(in, p.n);
        if (false) {
        }
        AOFC_PARAM_FIELDS(AOFC_M, AOFC_M, AOFC_S)
        else if (detail::read_scalar(in, x)) {
            ok = true;
            if (name == "act_delay") p.act_delay = static_cast<int>(x);
            else if (name == "nn_spacing") p.nn_spacing = static_cast<int>(x);
            else if (name == "adaptive") p.adaptive = x != 0;
            else if (name == "hedge") p.hedge = x != 0;
            else ok = false;
        }
#undef AOFC_M
#undef AOFC_S
        if (!ok) return path + ": bad or unknown field " + name;
        ++seen;
    }
    if (seen != 39) return path + ": expected 39 fields, read " + std::to_string(seen);
    return {};
}

}  // namespace tools
}  // namespace aofc
