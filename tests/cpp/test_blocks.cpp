// Each block of the paper on its own against the NumPy reference, bit for bit (data written by
// block_data.py from aofc_rt.reference's functions of the same names): reference_model,
// compensator, observer, nn, inversion, actuator_model.
//   test_blocks R50_DESIGN R50_BLOCKS WIDE_DESIGN WIDE_BLOCKS
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <aofc/aofc.hpp>
#include <design_file.hpp>

#include "check.hpp"

namespace {

using Record = std::map<std::string, std::vector<double>>;

std::vector<std::pair<std::string, Record>> read_records(const std::string& path) {
    std::vector<std::pair<std::string, Record>> out;
    std::ifstream f(path);
    std::string line, block;
    Record rec;
    while (std::getline(f, line)) {
        std::istringstream in(line);
        std::string name;
        if (!(in >> name)) {
            if (!block.empty()) out.emplace_back(block, rec);
            block.clear();
            rec.clear();
            continue;
        }
        if (name == "block") {
            in >> block;
            continue;
        }
        std::size_t n = 0;
        in >> n;
        std::vector<double>& v = rec[name];
        for (std::size_t i = 0; i < n; ++i) {
            double x = 0;
            aofc::tools::detail::read_double(in, x);
            v.push_back(x);
        }
    }
    if (!block.empty()) out.emplace_back(block, rec);
    return out;
}

// Into an Eigen object row-major, or a scalar.
template <typename M>
void fill(const std::vector<double>& v, M& m) {
    CHECK(static_cast<Eigen::Index>(v.size()) == m.size());
    for (Eigen::Index i = 0; i < m.rows(); ++i)
        for (Eigen::Index j = 0; j < m.cols(); ++j) m(i, j) = v[static_cast<std::size_t>(i * m.cols() + j)];
}

bool same(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

template <typename M>
bool same(const M& m, const std::vector<double>& v) {
    if (static_cast<Eigen::Index>(v.size()) != m.size()) return false;
    for (Eigen::Index i = 0; i < m.rows(); ++i)
        for (Eigen::Index j = 0; j < m.cols(); ++j)
            if (!same(m(i, j), v[static_cast<std::size_t>(i * m.cols() + j)])) return false;
    return true;
}

// A State whose histories read back the newest-first arrays (newest at ring index 0).
template <class T>
void histories(aofc::State<T>& s, const std::vector<double>& v, const std::vector<double>& y,
               const std::vector<double>& u) {
    s.v_ring.setZero();
    s.y_ring.setZero();
    s.u_ring.setZero();
    s.head_h = 0;
    s.head_d = 0;
    for (std::size_t j = 0; j < v.size(); ++j) s.v_ring((T::hcap - static_cast<int>(j)) % T::hcap) = v[j];
    for (std::size_t j = 0; j < y.size(); ++j) s.y_ring((T::hcap - static_cast<int>(j)) % T::hcap) = y[j];
    for (std::size_t j = 0; j < u.size(); ++j) s.u_ring((T::dcap - static_cast<int>(j)) % T::dcap) = u[j];
}

template <class T>
int run(const std::string& design, const std::string& data) {
    using S = double;
    static aofc::Params<T> p;
    const std::string err = aofc::tools::read_design(design, p);
    CHECK(err.empty());
    if (!err.empty()) std::printf("%s\n", err.c_str());
    int checked = 0;
    for (auto& [block, r] : read_records(data)) {
        if (block == "reference_model") {
            typename T::VecR x, out;
            fill(r["x_rm"], x);
            const S d = aofc::reference_model::derivative(p, x, r["y_com"][0]);
            CHECK(same(d, r["derivative"][0]));
            CHECK(same(aofc::reference_model::v_rm(p, x, d), r["v_rm"][0]));
            aofc::reference_model::update(p, x, r["y_com"][0], r["v_h"][0], out);
            CHECK(same(out, r["update"]));
        } else if (block == "compensator") {
            typename T::VecNC eta, out;
            typename T::VecNM e_m;
            fill(r["eta"], eta);
            fill(r["e_m"], e_m);
            CHECK(same(aofc::compensator::output(p, eta, e_m), r["output"][0]));
            aofc::compensator::update(p, eta, e_m, out);
            CHECK(same(out, r["update"]));
        } else if (block == "observer") {
            typename T::VecNC eta;
            typename T::VecNM e_m;
            typename T::VecNE E_hat, out;
            typename T::VecZ z;
            fill(r["eta"], eta);
            fill(r["e_m"], e_m);
            fill(r["E_hat"], E_hat);
            aofc::observer::z<T>(e_m, eta, z);
            CHECK(same(z, r["z"]));
            aofc::observer::update(p, E_hat, z, out);
            CHECK(same(out, r["update"]));
            aofc::observer::update(p, E_hat, e_m, eta, out);  // z read in place
            CHECK(same(out, r["update"]));
        } else if (block == "nn") {
            static aofc::State<T> s;
            histories(s, r["v_hist"], r["y_hist"], {});
            typename T::VecMu mu;
            aofc::nn::input(p, s, r["y"][0], mu);
            CHECK(same(mu, r["mu"]));
            typename T::VecW W, W_new;
            typename T::MatV V, V_new;
            typename T::VecNE E_hat;
            fill(r["W"], W);
            fill(r["V"], V);
            fill(r["E_hat"], E_hat);
            aofc::nn::Forward<T> f;
            aofc::nn::forward(p, W, V, mu, f);
            CHECK(same(f.z, r["z"]) && same(f.sig, r["sig"]) && same(f.v_ad, r["v_ad"][0]));
            aofc::nn::update(p, W, V, mu, f, E_hat, W_new, V_new);
            CHECK(same(W_new, r["W_new"]) && same(V_new, r["V_new"]));
            // The fused pass that a core without vector registers runs (controller.hpp).
            typename T::VecN2 sv;
            W_new.setZero();
            CHECK(same(aofc::nn::forward_update_W(p, W, V, mu, E_hat, W_new, sv), r["v_ad"][0]));
            V_new = V;
            aofc::nn::update_V(p, V_new, mu, sv);
            CHECK(same(W_new, r["W_new"]) && same(V_new, r["V_new"]));
        } else if (block == "inversion") {
            typename T::VecNYB ybar;
            fill(r["ybar"], ybar);
            CHECK(same(aofc::inversion::command(p, r["v"][0], r["y"][0], ybar), r["command"][0]));
        } else if (block == "actuator_model") {
            static aofc::State<T> s;
            histories(s, {}, {}, r["u_hist"]);
            const S u_del = aofc::actuator_model::delayed_command(p, s, r["u_cmd"][0]);
            CHECK(same(u_del, r["delayed"][0]));
            CHECK(same(aofc::actuator_model::update(p, r["u_hat"][0], u_del), r["update"][0]));
            CHECK(same(aofc::actuator_model::hedge(p, r["u_cmd"][0], r["u_hat"][0]), r["hedge"][0]));
        } else {
            CHECK(false);
            std::printf("unknown block %s\n", block.c_str());
        }
        ++checked;
    }
    std::printf("%s: %d block records\n", data.c_str(), checked);
    CHECK(checked >= 6 * 40);
    return checked;
}

}  // namespace

int main(int argc, char** argv) {
    if (argc != 5) {
        std::printf("usage: %s R50_DESIGN R50_BLOCKS WIDE_DESIGN WIDE_BLOCKS\n", argv[0]);
        return 2;
    }
    run<aofc::Traits<3, 0, 1, 5, 5>>(argv[1], argv[2]);
    run<aofc::Traits<4, 1, 2, 6, 3>>(argv[3], argv[4]);
    return check::report();
}
