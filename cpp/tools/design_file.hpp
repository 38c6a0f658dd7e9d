// Reads a design written by aofc_rt.design.Design.save_text into aofc::Params (tests, benchmarks).
// Not part of the real-time core: it uses iostreams, strings and the heap, and is meant for the
// ground, not the loop. aofc_rt.design_text reads the same files with the same rules and messages
// ("FILE:LINE: FIELD: condition"); tests/cpp/text_reader_files.py holds the two to it.
#pragma once

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <aofc/params.hpp>

namespace aofc {
namespace tools {

namespace detail {
// Where iostreams split words in the C locale; Python's str.split would also split at \x1c-\x1f.
inline bool is_space(char ch) {
    return ch == ' ' || ch == '\t' || ch == '\n' || ch == '\v' || ch == '\f' || ch == '\r';
}
inline std::vector<std::string> words_of(const std::string& line) {
    std::vector<std::string> w;
    std::size_t i = 0;
    while (i < line.size()) {
        while (i < line.size() && is_space(line[i])) ++i;
        const std::size_t start = i;
        while (i < line.size() && !is_space(line[i])) ++i;
        if (i > start) w.push_back(line.substr(start, i - start));
    }
    return w;
}
inline bool is_digit(char ch) { return ch >= '0' && ch <= '9'; }
inline bool digits(const std::string& s, std::size_t& i) {
    const std::size_t start = i;
    while (i < s.size() && is_digit(s[i])) ++i;
    return i > start;
}
inline bool same_word(const std::string& s, std::size_t from, const char* word) {
    std::size_t i = 0;
    for (; word[i] != '\0'; ++i)
        if (from + i >= s.size() || (s[from + i] | 0x20) != word[i]) return false;
    return from + i == s.size();
}
// A decimal number or inf / infinity / nan (any case), signed or not: what both strtod and Python's
// float read alike. Hex, "nan(...)" (strtod) and digits with underscores (float) are not numbers here.
inline bool real_syntax(const std::string& s) {
    std::size_t i = (!s.empty() && (s[0] == '+' || s[0] == '-')) ? 1 : 0;
    if (same_word(s, i, "inf") || same_word(s, i, "infinity") || same_word(s, i, "nan")) return true;
    const bool whole = digits(s, i);
    bool frac = false;
    if (i < s.size() && s[i] == '.') {
        ++i;
        frac = digits(s, i);
    }
    if (!whole && !frac) return false;
    if (i < s.size() && (s[i] == 'e' || s[i] == 'E')) {
        ++i;
        if (i < s.size() && (s[i] == '+' || s[i] == '-')) ++i;
        if (!digits(s, i)) return false;
    }
    return i == s.size();
}
inline bool parse_real(const std::string& tok, double& x) {
    if (!real_syntax(tok)) return false;
    x = std::strtod(tok.c_str(), nullptr);  // out of range: ±HUGE_VAL or 0, as Python's float
    return true;
}
// Signed decimal digits only (no spaces, no underscores), within long long.
inline bool parse_whole(const std::string& tok, long long& v) {
    std::size_t i = (!tok.empty() && (tok[0] == '+' || tok[0] == '-')) ? 1 : 0;
    if (!digits(tok, i) || i != tok.size()) return false;
    errno = 0;
    v = std::strtoll(tok.c_str(), nullptr, 10);
    return errno != ERANGE;
}
// strtod, unlike operator>>, reads "inf" (an unbounded guard).
inline bool read_double(std::istream& in, double& x) {
    std::string tok;
    return static_cast<bool>(in >> tok) && parse_real(tok, x);
}

// The largest header word: the sizes that follow from the header are C ints (n1 * nn_spacing).
constexpr long long kMaxHeaderWord = 32767;
// A count beyond it is refused before any conversion to an integer type.
constexpr double kMaxCount = 1e9;

inline std::string at(const std::string& path, int line, const std::string& field, const std::string& problem) {
    return path + ":" + std::to_string(line) + ": " + field + ": " + problem;
}
inline std::string quoted(const std::string& s) { return "'" + s + "'"; }

// Header word `field` (line 1): a whole number in [0, kMaxHeaderWord].
inline std::string header_word(const std::string& path, const char* field, const std::string& tok, long long& v) {
    if (!parse_whole(tok, v) || v < 0 || v > kMaxHeaderWord)
        return at(path, 1, field, "must be a whole number in [0, " + std::to_string(kMaxHeaderWord) + "], got " + quoted(tok));
    return {};
}
// The relations the sizes need (n_v = n1 - r >= 1, ...), before anything is sized by them.
inline std::string header_dims(const std::string& path, const long long d[5]) {
    const char* names[5] = {"r", "n_c", "n_ybar", "n1", "n2"};
    const bool ok[5] = {d[0] >= 1, d[1] >= 0, d[2] >= 0 && d[2] < d[0], d[3] >= d[0] + 1, d[4] >= 1};
    const char* cond[5] = {">= 1", ">= 0", "in [0, r)", ">= r + 1", ">= 1"};
    for (int i = 0; i < 5; ++i)
        if (!ok[i]) return at(path, 1, names[i], std::string("must be ") + cond[i] + ", got " + std::to_string(d[i]));
    return {};
}
template <class T>
std::string header_instantiation(const std::string& path, const long long d[5]) {
    if (d[0] != T::r || d[1] != T::n_c || d[2] != T::n_ybar || d[3] != T::n1 || d[4] != T::n2)
        return at(path, 1, "header", "dimensions differ from this instantiation");
    return {};
}

// The rows and columns of a shape string in use (Sizes::dims_of): a scalar is 1 1, a vector n 1.
inline bool shape_of(const Sizes& z, const char* shape, long long& rows, long long& cols) {
    int d[2] = {0, 0};
    const int nd = z.dims_of(shape, d);
    if (nd < 0) return false;
    rows = nd >= 1 ? d[0] : 1;
    cols = nd == 2 ? d[1] : 1;
    return true;
}

enum class Kind { real, bound, count, flag, any };

// The kind's condition on every value; empty if it holds.
inline std::string kind_problem(Kind kind, const std::vector<double>& x) {
    for (const double v : x) {
        if (kind == Kind::real && !std::isfinite(v)) return "must be finite";
        if (kind == Kind::bound && !(v > 0)) return "must be positive (inf for no bound)";
        if (kind == Kind::count && !(std::isfinite(v) && std::fabs(v) <= kMaxCount && v == std::trunc(v)))
            return "must be a whole number";
        if (kind == Kind::flag && !(v == 0.0 || v == 1.0)) return "must be 0 or 1";
    }
    return {};
}

// Kept in the field's storage: the shape in use (a filter's n_f rows of its capacity FCAP), the rest
// zero. A count is converted only once kind_problem has bounded it.
template <typename M>
bool store(M& m, const std::vector<double>& x, long long rows, long long cols) {
    if (rows > m.rows() || cols > m.cols()) return false;
    m.setZero();
    for (Eigen::Index i = 0; i < rows; ++i)
        for (Eigen::Index j = 0; j < cols; ++j) m(i, j) = static_cast<typename M::Scalar>(x[static_cast<std::size_t>(i * cols + j)]);
    return true;
}
inline bool store(double& s, const std::vector<double>& x, long long, long long) {
    s = x[0];
    return true;
}
inline bool store(float& s, const std::vector<double>& x, long long, long long) {
    s = static_cast<float>(x[0]);
    return true;
}
inline bool store(bool& s, const std::vector<double>& x, long long, long long) {
    s = x[0] == 1.0;
    return true;
}
inline bool store(int& s, const std::vector<double>& x, long long, long long) {
    s = count_cast<int>(static_cast<long long>(x[0]));
    return true;
}
inline bool store(std::int8_t& s, const std::vector<double>& x, long long, long long) {
    s = count_cast<std::int8_t>(static_cast<long long>(x[0]));
    return true;
}
// A field this instantiation does not use (the filter's, FCAP = 0): checked, not kept.
inline bool store(Unused&, const std::vector<double>&, long long, long long) { return true; }

// One line "name rows cols values…" of the entry names[index], on line `line` of the file: the name
// in its place (a missing, repeated or unknown one named), the size, the values and their kind.
template <typename F>
std::string read_line(std::istream& f, const std::string& path, int line, const char* const* names, int count, int index,
                      F& field, Kind kind, const Sizes& z, const char* shape) {
    const std::string name = names[index];
    std::string text;
    if (!std::getline(f, text)) return at(path, line, name, "missing: the file ends early (truncated?)");
    const std::vector<std::string> w = words_of(text);
    if (w.empty()) return at(path, line, name, "expected this field, got an empty line");
    if (w[0] != name) {
        for (int j = 0; j < count; ++j)
            if (w[0] == names[j])
                return at(path, line, name,
                          j < index ? "expected this field, got " + quoted(w[0]) + " (repeated: it is on line " + std::to_string(j + 2) + ")"
                                    : "missing: this line holds " + quoted(w[0]) + ", a later field");
        return at(path, line, name, "expected this field, got " + quoted(w[0]) + " (no such field)");
    }
    long long rows = 0, cols = 0, r = -1, c = -1;
    if (!shape_of(z, shape, rows, cols)) return at(path, line, name, "no shape for this instantiation");
    if (w.size() < 3 || !parse_whole(w[1], r) || !parse_whole(w[2], c) || r != rows || c != cols) {
        std::string got = w.size() > 1 ? w[1] : "";
        if (w.size() > 2) got += " " + w[2];
        return at(path, line, name, "expected size " + std::to_string(rows) + " " + std::to_string(cols) + ", got " + quoted(got));
    }
    const std::size_t n = static_cast<std::size_t>(rows * cols);
    if (w.size() - 3 != n)
        return at(path, line, name, "expected " + std::to_string(n) + " values, got " + std::to_string(w.size() - 3));
    std::vector<double> x(n);
    for (std::size_t i = 0; i < n; ++i)
        if (!parse_real(w[i + 3], x[i])) return at(path, line, name, "not a number: " + quoted(w[i + 3]));
    const std::string bad = kind_problem(kind, x);
    if (!bad.empty()) return at(path, line, name, bad);
    if (!store(field, x, rows, cols)) return at(path, line, name, "exceeds the compiled capacity");
    return {};
}

// What follows the last entry: nothing (the final newline aside).
inline std::string read_end(std::istream& f, const std::string& path, int line) {
    std::string text;
    if (!std::getline(f, text)) return {};
    const std::vector<std::string> w = words_of(text);
    return at(path, line, w.empty() ? std::string("line") : w[0], "unexpected: every field has been read");
}
}  // namespace detail

// Returns an empty string on success, else "FILE:LINE: FIELD: what is wrong"; p is left as it was
// unless the whole file reads. Each field must appear once, in the core's order (AOFC_PARAMS).
template <class T>
std::string read_design(const std::string& path, Params<T>& p) {
    using detail::at;
    std::ifstream f(path, std::ios::binary);
    if (!f) return path + ": cannot be opened";
    std::string text;
    std::getline(f, text);
    const std::vector<std::string> head = detail::words_of(text);
    if (head.size() < 2 || head[0] != "aofc-design")
        return at(path, 1, "header", "not an aofc-design file (line 1 must start with 'aofc-design 1')");
    if (head[1] != "1") return at(path, 1, "header", "version " + detail::quoted(head[1]) + ", this reader knows version 1");
    if (head.size() == 7)
        return at(path, 1, "dt", "missing: the header has no sample period (a file from an older Design.save_text; save the design again)");
    if (head.size() != 8)
        return at(path, 1, "header", "expected 'aofc-design 1 r n_c n_ybar n1 n2 dt', got " + std::to_string(head.size() - 2) +
                                         " values after the version");
    const char* header_names[5] = {"r", "n_c", "n_ybar", "n1", "n2"};
    long long d[5] = {0, 0, 0, 0, 0};
    for (int i = 0; i < 5; ++i) {
        const std::string bad = detail::header_word(path, header_names[i], head[static_cast<std::size_t>(2 + i)], d[i]);
        if (!bad.empty()) return bad;
    }
    double dt = 0;
    if (!detail::parse_real(head[7], dt)) return at(path, 1, "dt", "must be a number, got " + detail::quoted(head[7]));
    if (!(std::isfinite(dt) && dt > 0)) return at(path, 1, "dt", "must be positive and finite, got " + head[7]);
    std::string bad = detail::header_dims(path, d);
    if (bad.empty()) bad = detail::header_instantiation<T>(path, d);
    if (!bad.empty()) return bad;

    // Read into a copy, so that a bad file leaves p as it was (no field holds another file's value).
    const auto q = std::make_unique<Params<T>>();
    q->filter_order = 0;
    q->act_delay = 0;
    const char* const names[] = {
#define AOFC_TOOLS_NAME_(name, kind, type, shape, doc) #name,
        AOFC_PARAMS(AOFC_TOOLS_NAME_)
#undef AOFC_TOOLS_NAME_
    };
    const int count = static_cast<int>(sizeof names / sizeof names[0]);
    int index = 0;
#define AOFC_READ(n, kind, type, shape, doc)                                                                       \
    if (bad.empty()) {                                                                                             \
        bad = detail::read_line(f, path, index + 2, names, count, index, q->n, detail::Kind::kind, q->param_sizes(), \
                                shape);                                                                            \
        ++index;                                                                                                   \
    }                                                                                                              \
    if (bad.empty() && std::string(#n) == "filter_order" && (q->filter_order < 0 || q->filter_order > T::fcap))     \
        bad = at(path, index + 1, "filter_order", q->filter_order < 0 ? "must be >= 0" : "exceeds the compiled capacity FCAP");
    AOFC_PARAMS(AOFC_READ)
#undef AOFC_READ
    if (bad.empty()) bad = detail::read_end(f, path, count + 2);
    if (bad.empty()) p = *q;
    return bad;
}

}  // namespace tools
}  // namespace aofc
