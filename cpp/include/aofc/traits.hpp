// Dimensions and fixed-size storage types of one controller instantiation.
#pragma once

#include <Eigen/Core>

namespace aofc {

// R: relative degree r; NC: compensator order n_c; NYB: extra measurements ȳ; N1: NN input window
// n1 (eq. 38); N2: hidden neurons; HCAP, DCAP: capacities [samples] of the input/output history and
// of the actuator-model delay line (the spacing d and the delay are run-time values within them).
template <int R, int NC, int NYB, int N1, int N2, int HCAP = 64, int DCAP = 64, typename ScalarT = double>
struct Traits {
    static_assert(R >= 1, "relative degree r must be >= 1");
    static_assert(NC >= 0 && NYB >= 0, "n_c and n_ybar must be >= 0");
    static_assert(NYB < R, "each extra measurement is a derivative of y below order r");
    static_assert(N1 >= R + 1, "eq. 38 needs n1 > r so that mu holds at least one past v");
    static_assert(N2 >= 1, "at least one hidden neuron");
    static_assert(HCAP >= N1 && DCAP >= 1, "history capacities too small");

    using Scalar = ScalarT;
    static constexpr int r = R;
    static constexpr int n_c = NC;
    static constexpr int n_ybar = NYB;
    static constexpr int n_m = 1 + NYB;           // measured error signals e_m = [e, derivatives]
    static constexpr int n_e = R + NC;            // E = [e, ė, …, e^(r-1), η] (eq. 31)
    static constexpr int n_z = n_m + NC;          // z = [e_m, η] (eq. 32)
    static constexpr int n1 = N1;
    static constexpr int n2 = N2;
    static constexpr int n_v = N1 - R;            // past pseudo-controls in μ
    static constexpr int n_mu = 2 * N1 - R + 1;   // remark 4
    static constexpr int hcap = HCAP;
    static constexpr int dcap = DCAP;

    template <int Rows, int Cols>
    using Mat = Eigen::Matrix<Scalar, Rows, Cols, Cols == 1 ? Eigen::ColMajor : Eigen::RowMajor>;  // row-major as NumPy
    template <int Rows>
    using Vec = Eigen::Matrix<Scalar, Rows, 1>;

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
    using VecW = Vec<N2 + 1>;                     // output weights with the output bias first
    using VecMu = Vec<n_mu>;
    using MatV = Mat<n_mu, N2>;                   // input weights, row 0 the hidden biases
    using VecH = Vec<HCAP>;
    using VecD = Vec<DCAP>;
};

}  // namespace aofc
