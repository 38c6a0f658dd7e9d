// Dimensions and fixed-size storage types of one controller instantiation.
#pragma once

#include <type_traits>

#include <Eigen/Core>

#include "hints.hpp"

namespace aofc {

// The dimensions that follow from (r, n_c, n_ybar, n1, n2): one formula each, for Traits and for
// aofc_rt.spec (the binding exports dims()).
struct Dims {
    int r, n_c, n_ybar, n1, n2;
    int n_m, n_e, n_z, n_v, n_mu, n_w, n_zeta;
};

constexpr Dims dims(int r, int n_c, int n_ybar, int n1, int n2) noexcept {
    return {r, n_c, n_ybar, n1, n2,
            1 + n_ybar,        // n_m: measured error signals e_m = [e, derivatives]
            r + n_c,           // n_e: E = [e, ė, …, e^(r-1), η] (eq. 31)
            1 + n_ybar + n_c,  // n_z: z = [e_m, η] (eq. 32)
            n1 - r,            // n_v: past pseudo-controls in μ
            2 * n1 - r + 1,    // n_mu: remark 4
            n2 + 1,            // n_w: output weights with the output bias first
            2 + n_ybar};       // n_zeta: the Δ_h estimate's inputs ζ = [y, ȳ, û]
}

// History lengths a checkpoint holds for a spacing d: v[k-1] … v[k-1-(n_v-1)d], y[k-1] … y[k-(n1-1)d].
constexpr int len_v_hist(const Dims& g, int nn_spacing) noexcept { return (g.n_v - 1) * nn_spacing + 1; }
constexpr int len_y_hist(const Dims& g, int nn_spacing) noexcept { return (g.n1 - 1) * nn_spacing; }

// Default ring capacities [samples]: enough for d and the delay at every rate up to 1 kHz.
constexpr int kDefaultHcap = 64, kDefaultDcap = 64;
// Default capacity of the Δ_h estimate's filter order (the composite law and the observer
// baseline); 0 compiles them out (a paper-only controller keeps its size and code).
constexpr int kDefaultFcap = 4;

// The sizes behind the shape strings of AOFC_PARAMS and AOFC_CHECKPOINT (state.hpp): a Dims member name, a
// history length, or the numbers 1 and 2. No heap: names are compared in place.
struct Sizes {
    Dims g;
    int len_v_hist = 0, len_y_hist = 0, act_delay = 0, n_f = 0;

    // The value of the token name[0, n), or -1 if it is none of these.
    int size(const char* name, int n) const noexcept {
        const auto is = [name, n](const char* w) {
            int i = 0;
            for (; i < n && w[i] != '\0'; ++i)
                if (w[i] != name[i]) return false;
            return i == n && w[i] == '\0';
        };
        const int values[] = {g.r, g.n_c, g.n_ybar, g.n1, g.n2, g.n_m, g.n_e, g.n_z, g.n_v, g.n_mu, g.n_w,
                              g.n_zeta, len_v_hist, len_y_hist, act_delay, n_f, n_f > 0 ? g.n_zeta : 0, 1, 2};
        const char* const names[] = {"r", "n_c", "n_ybar", "n1", "n2", "n_m", "n_e", "n_z", "n_v", "n_mu", "n_w",
                                     "n_zeta", "len_v_hist", "len_y_hist", "act_delay", "n_f", "n_zeta_f", "1", "2"};
        for (int k = 0; k < static_cast<int>(sizeof names / sizeof names[0]); ++k)
            if (is(names[k])) return values[k];
        return -1;
    }

    // The dimensions of a shape string into dims[0..1]; returns how many (0 for a scalar), -1 if
    // a token is unknown or there are more than two.
    AOFC_COLD int dims_of(const char* spec, int dims[2]) const noexcept {
        int ndim = 0, start = 0;
        for (int i = 0; i < 64; ++i) {
            if (spec[i] == ',' || spec[i] == '\0') {
                if (i > start) {
                    if (ndim == 2) return -1;
                    const int v = size(spec + start, i - start);
                    if (v < 0) return -1;
                    dims[ndim++] = v;
                }
                if (spec[i] == '\0') return ndim;
                start = i + 1;
            }
        }
        return -1;
    }
};

// The type of a value that this instantiation never uses (a filter parameter with FCAP = 0): empty,
// so with [[no_unique_address]] it takes no room.
struct Unused {};

// R: relative degree r; NC: compensator order n_c; NYB: extra measurements ȳ; N1: NN input window
// n1 (eq. 38); N2: hidden neurons; HCAP, DCAP: capacities [samples] of the input/output history and
// of the actuator-model delay line (the spacing d and the delay are run-time values within them);
// FCAP: capacity of the filter order n_f of the Δ_h estimate (a run-time value within it).
template <int R, int NC, int NYB, int N1, int N2, int HCAP = kDefaultHcap, int DCAP = kDefaultDcap,
          typename ScalarT = double, int FCAP = kDefaultFcap>
struct Traits {
    static_assert(R >= 1, "relative degree r must be >= 1");
    static_assert(NC >= 0 && NYB >= 0, "n_c and n_ybar must be >= 0");
    static_assert(NYB < R, "each extra measurement is a derivative of y below order r");
    static_assert(N1 >= R + 1, "eq. 38 needs n1 > r so that mu holds at least one past v");
    static_assert(N2 >= 1, "at least one hidden neuron");
    static_assert(HCAP >= N1 && DCAP >= 1, "history capacities too small");
    static_assert(FCAP >= 0, "filter capacity must be >= 0");

    using Scalar = ScalarT;
    static constexpr Dims dims = aofc::dims(R, NC, NYB, N1, N2);
    static constexpr int r = R;
    static constexpr int n_c = NC;
    static constexpr int n_ybar = NYB;
    static constexpr int n_m = dims.n_m;
    static constexpr int n_e = dims.n_e;
    static constexpr int n_z = dims.n_z;
    static constexpr int n1 = N1;
    static constexpr int n2 = N2;
    static constexpr int n_v = dims.n_v;
    static constexpr int n_mu = dims.n_mu;
    static constexpr int n_w = dims.n_w;
    static constexpr int hcap = HCAP;
    static constexpr int dcap = DCAP;
    static constexpr int fcap = FCAP;
    static constexpr int n_zeta = dims.n_zeta;

    // Row-major as NumPy. DontAlign: no padding to 16 bytes between members (a controller's RAM
    // is the size of its numbers); Eigen then uses unaligned vector loads, which cost the same here.
    template <int Rows, int Cols>
    using Mat = Eigen::Matrix<Scalar, Rows, Cols, (Cols == 1 ? Eigen::ColMajor : Eigen::RowMajor) | Eigen::DontAlign>;
    template <int Rows>
    using Vec = Eigen::Matrix<Scalar, Rows, 1, Eigen::ColMajor | Eigen::DontAlign>;

    using VecR = Vec<R>;
    using MatRR = Mat<R, R>;
    using MatR2 = Mat<R, 2>;
    using VecNC = Vec<NC>;
    using VecNYB = Vec<NYB>;
    using VecNM = Vec<n_m>;
    using MatMR = Mat<n_m, R>;
    using MatCC = Mat<NC, NC>;
    using MatCM = Mat<NC, n_m>;
    using VecNE = Vec<n_e>;
    using MatEE = Mat<n_e, n_e>;
    using MatEZ = Mat<n_e, n_z>;
    using VecN2 = Vec<N2>;
    using VecW = Vec<n_w>;                        // output weights with the output bias first
    using VecZ = Vec<n_z>;
    using VecMu = Vec<n_mu>;
    using MatV = Mat<n_mu, N2>;                   // input weights, row 0 the hidden biases
    using VecH = Vec<HCAP>;
    using VecD = Vec<DCAP>;
    using VecF = Vec<FCAP>;                       // a filter's states (n_f of them in use)
    using MatFF = Mat<FCAP, FCAP>;
    using MatFZ = Mat<FCAP, n_zeta>;
    using MatFW = Mat<FCAP, n_w>;                 // the filtered regressor's states, one column per weight
    using VecZeta = Vec<n_zeta>;
    using VecZetaF = Vec<(FCAP > 0 ? n_zeta : 0)>;  // the estimate's feedthrough: none without a filter
    using ScalarF = std::conditional_t<(FCAP > 0), Scalar, Unused>;  // a filter scalar
};

}  // namespace aofc
