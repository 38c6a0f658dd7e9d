// The oracle for the generated C API where there is no Python one (float): aofc::Controller on
// NAME::Traits with the parameters read from the design file by cpp/tools/design_file.hpp
// (each number strtod'ed and static_cast to the scalar), not from NAME.hpp's literals; otherwise
// the protocol and the output bytes of replay.c, so the two files must be equal byte for byte.
// Build: g++ -std=c++17 -DAOFC_NAME=NAME '-DAOFC_HEADER="NAME.h"' '-DAOFC_HPP="NAME.hpp"' oracle.cpp
// Usage: oracle DESIGN_FILE INPUT OUTPUT
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>

#include <aofc/aofc.hpp>
#include <aofc/frame.hpp>

#include "../../cpp/tools/design_file.hpp"
#include AOFC_HEADER
#include AOFC_HPP

#define CAT_(a, b) a##b
#define CAT(a, b) CAT_(a, b)
#define F(x) CAT(AOFC_NAME, x)

using T = AOFC_NAME::Traits;
using S = T::Scalar;
using checkpoint_t = F(_checkpoint_t);
using telemetry_t = F(_telemetry_t);

namespace {
// An entry into its C field: the first n values (a history's used length), the rest 0.
template <class M, std::size_t N>
void copy_out(const M& m, int n, S (&dst)[N]) {
    for (std::size_t i = 0; i < N; ++i) dst[i] = static_cast<int>(i) < n ? m(static_cast<Eigen::Index>(i)) : S(0);
}
template <class M, std::size_t R, std::size_t C>
void copy_out(const M& m, int, S (&dst)[R][C]) {
    for (std::size_t i = 0; i < R; ++i)
        for (std::size_t j = 0; j < C; ++j) dst[i][j] = m(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j));
}
void copy_out(S x, int, S& dst) { dst = x; }
template <class M, std::size_t N>
void copy_in(const S (&src)[N], int n, M& m) {
    m.setZero();
    for (int i = 0; i < n; ++i) m(i) = src[i];
}
template <class M, std::size_t R, std::size_t C>
void copy_in(const S (&src)[R][C], int, M& m) {
    for (std::size_t i = 0; i < R; ++i)
        for (std::size_t j = 0; j < C; ++j) m(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = src[i][j];
}
void copy_in(const S& src, int, S& x) { x = src; }

int length(const aofc::Sizes& sz, const char* shape) {
    int d[2] = {0, 0};
    const int nd = sz.dims_of(shape, d);
    return nd == 0 ? 1 : nd == 1 ? d[0] : d[0] * d[1];
}

void save(const aofc::Controller<T>& c, checkpoint_t& out) {
    const aofc::Checkpoint<T> k = c.checkpoint();
    const aofc::Sizes sz = aofc::sizes_of(c.params());
#define ORACLE_OUT(name, type, shape, doc) copy_out(k.name, length(sz, shape), out.name);
    AOFC_CHECKPOINT(ORACLE_OUT)
#undef ORACLE_OUT
    out.nn_spacing = k.nn_spacing;
    out.act_delay = k.act_delay;
}

int restore(aofc::Controller<T>& c, const checkpoint_t& in) {
    aofc::Checkpoint<T> k;
    const aofc::Sizes sz = aofc::sizes_of(c.params());
#define ORACLE_IN(name, type, shape, doc) copy_in(in.name, length(sz, shape), k.name);
    AOFC_CHECKPOINT(ORACLE_IN)
#undef ORACLE_IN
    k.nn_spacing = in.nn_spacing;
    k.act_delay = in.act_delay;
    return static_cast<int>(c.set_state(k).result);
}

template <class V>
void put(std::FILE* out, const V& v) { std::fwrite(&v, sizeof v, 1, out); }
template <class V>
bool get(std::FILE* in, V& v) { return std::fread(&v, sizeof v, 1, in) == 1; }
}  // namespace

int main(int argc, char** argv) {
    if (argc != 4) return std::fprintf(stderr, "usage: oracle DESIGN_FILE INPUT OUTPUT\n"), 2;
    static aofc::Params<T> p;
    const std::string bad = aofc::tools::read_design(argv[1], p);
    if (!bad.empty()) return std::fprintf(stderr, "oracle: %s\n", bad.c_str()), 2;
    static aofc::Controller<T> c;
    if (c.init(p).result != aofc::Result::kOk) return std::fprintf(stderr, "oracle: init refused\n"), 2;
    std::FILE* in = std::fopen(argv[2], "rb");
    std::FILE* out = std::fopen(argv[3], "wb");
    if (in == nullptr || out == nullptr) return std::fprintf(stderr, "oracle: cannot open files\n"), 2;
    put(out, std::uint32_t(sizeof(checkpoint_t)));
    put(out, std::uint32_t(sizeof(telemetry_t)));
    put(out, std::uint32_t(sizeof(S)));
    put(out, std::uint32_t(F(_STORAGE_BYTES)));
    put(out, std::uint32_t(sizeof(aofc::Controller<T>)));
    static checkpoint_t slot, data;
    std::uint32_t op = 0, seq = 0;
    while (get(in, op)) {
        if (op == 1) {
            double v[2 + T::n_ybar];
            if (!get(in, v)) return 2;
            T::VecNYB ybar;
            for (int i = 0; i < T::n_ybar; ++i) ybar(i) = static_cast<S>(v[2 + i]);
            const double u = static_cast<double>(c.step(static_cast<S>(v[0]), static_cast<S>(v[1]), ybar));
            telemetry_t t;
            std::memset(&t, 0, sizeof t);
#define ORACLE_TEL(name, doc) t.name = c.telemetry().name;
            AOFC_TELEMETRY(ORACLE_TEL)
#undef ORACLE_TEL
            t.status = c.telemetry().status;
            unsigned char frame[aofc::frame::kBytes];
            const std::size_t n = aofc::frame::write(c, seq++, frame, sizeof frame);
            put(out, u);
            put(out, std::uint32_t(c.telemetry().status));
            put(out, t);
            put(out, std::uint32_t(n));
            std::fwrite(frame, 1, n, out);
        } else if (op == 2) {
            std::int32_t on = 0;
            if (!get(in, on)) return 2;
            c.engage(on != 0);
        } else if (op == 3) {
            std::memset(&slot, 0, sizeof slot);
            save(c, slot);
            put(out, std::int32_t(0));
            put(out, slot);
        } else if (op == 4) {
            put(out, std::int32_t(restore(c, slot)));
        } else if (op == 5) {
            if (!get(in, data)) return 2;
            put(out, std::int32_t(restore(c, data)));
        } else if (op == 6) {
            c.reset();
        } else {
            return std::fprintf(stderr, "oracle: unknown op %u\n", unsigned(op)), 2;
        }
    }
    return std::fclose(out) == 0 ? 0 : 2;
}
