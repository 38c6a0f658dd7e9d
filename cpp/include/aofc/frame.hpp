// Telemetry frames: one step's adaptive internals in a fixed, versioned, little-endian binary
// layout, for a downlink or a flight recorder. aofc_rt.telemetry.decode reads them.
//
//   offset  size  field
//        0     4  magic 0x54464F41 ("AOFT" in byte order)
//        4     2  version (kFrameVersion)
//        6     2  length of the whole frame [bytes] (kFrameBytes)
//        8     …  the AOFC_FRAME fields in order (u32: 4 bytes, f64: 8 bytes IEEE-754)
//   len - 4    4  CRC-32 (IEEE 802.3, as zlib.crc32) of every byte before it
//
// Every f64 field is written as float64 whatever the scalar type (a float widens exactly), and
// every field little-endian whatever the host's byte order. No heap, no exceptions.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>

#include "controller.hpp"
#include "linalg.hpp"

// X(name, type, meaning): the fields after the 8-byte header, in order (aofc_rt.telemetry.FIELDS
// is the same list; tests/python/test_export.py checks it against this one).
#define AOFC_FRAME(X)                                                   \
    X(seq, u32, "sequence counter, the caller's")                       \
    X(status, u32, "status bits of the step (aofc::Status)")            \
    X(e, f64, "tracking error e = y_RM - y (eq. 17)")                   \
    X(v_rm, f64, "reference model pseudo-control (eq. 24)")             \
    X(v_dc, f64, "compensator output (eq. 27)")                         \
    X(v_ad, f64, "NN output times nn_gain (eq. 39)")                    \
    X(v_h, f64, "hedge (eq. 49)")                                       \
    X(u_cmd, f64, "actuator command (eq. 13)")                          \
    X(u_hat, f64, "actuator model position before the step")            \
    X(W_norm, f64, "‖W‖_F after the step (squares summed in order)")    \
    X(V_norm, f64, "‖V‖_F after the step (squares summed row by row)")  \
    X(nn_gain, f64, "share of the NN in v during the step")

namespace aofc {
namespace frame {

constexpr std::uint32_t kMagic = 0x54464F41u;
constexpr std::uint16_t kVersion = 1;
constexpr std::size_t kHeaderBytes = 8;

namespace detail {
constexpr std::size_t bytes_u32 = 4, bytes_f64 = 8;
// NOLINTNEXTLINE(bugprone-macro-parentheses): a term of a sum over the X-macro list
#define AOFC_FRAME_BYTES(name, type, doc) +detail::bytes_##type
}  // namespace detail

constexpr std::size_t kBytes = kHeaderBytes AOFC_FRAME(AOFC_FRAME_BYTES) + 4;
#undef AOFC_FRAME_BYTES
static_assert(kBytes < 65536, "the length field is 16 bits");

// One frame's values before encoding.
struct Values {
#define AOFC_FRAME_VALUE_u32 std::uint32_t
#define AOFC_FRAME_VALUE_f64 double
#define AOFC_FRAME_DECLARE(name, type, doc) AOFC_FRAME_VALUE_##type name = 0;
    AOFC_FRAME(AOFC_FRAME_DECLARE)
#undef AOFC_FRAME_DECLARE
#undef AOFC_FRAME_VALUE_u32
#undef AOFC_FRAME_VALUE_f64
};

template <class T>
Values values(const Controller<T>& c, std::uint32_t seq) noexcept {
    const auto& t = c.telemetry();
    Values v;
    v.seq = seq;
    v.status = static_cast<std::uint32_t>(t.status);
    v.e = static_cast<double>(t.e);
    v.v_rm = static_cast<double>(t.v_rm);
    v.v_dc = static_cast<double>(t.v_dc);
    v.v_ad = static_cast<double>(t.v_ad);
    v.v_h = static_cast<double>(t.v_h);
    v.u_cmd = static_cast<double>(t.u_cmd);
    v.u_hat = static_cast<double>(t.u_hat);
    v.W_norm = static_cast<double>(linalg::frobenius(c.state().W));
    v.V_norm = static_cast<double>(linalg::frobenius(c.state().V));
    v.nn_gain = static_cast<double>(t.nn_gain);
    return v;
}

// CRC-32 (reflected polynomial 0xEDB88320, initial and final xor 0xFFFFFFFF), four bits a step
// from a 16-entry table: 64 bytes of constants instead of 1 KiB.
inline std::uint32_t crc32(const unsigned char* p, std::size_t n) noexcept {
    static constexpr std::uint32_t table[16] = {
        0x00000000u, 0x1DB71064u, 0x3B6E20C8u, 0x26D930ACu, 0x76DC4190u, 0x6B6B51F4u, 0x4DB26158u, 0x5005713Cu,
        0xEDB88320u, 0xF00F9344u, 0xD6D6A3E8u, 0xCB61B38Cu, 0x9B64C2B0u, 0x86D3D2D4u, 0xA00AE278u, 0xBDBDF21Cu};
    std::uint32_t c = 0xFFFFFFFFu;
    for (std::size_t i = 0; i < n; ++i) {
        c ^= p[i];
        c = (c >> 4) ^ table[c & 0xFu];
        c = (c >> 4) ^ table[c & 0xFu];
    }
    return c ^ 0xFFFFFFFFu;
}

namespace detail {
inline void put_u16(unsigned char*& b, std::uint16_t x) noexcept {
    for (int i = 0; i < 2; ++i) *b++ = static_cast<unsigned char>((x >> (8 * i)) & 0xFFu);
}
inline void put_u32(unsigned char*& b, std::uint32_t x) noexcept {
    for (int i = 0; i < 4; ++i) *b++ = static_cast<unsigned char>((x >> (8 * i)) & 0xFFu);
}
inline void put_f64(unsigned char*& b, double x) noexcept {
    std::uint64_t u = 0;
    static_assert(sizeof u == sizeof x, "IEEE-754 binary64");
    std::memcpy(&u, &x, sizeof u);
    for (int i = 0; i < 8; ++i) *b++ = static_cast<unsigned char>((u >> (8 * i)) & 0xFFu);
}
}  // namespace detail

// Encodes v into buf[0, kBytes); returns kBytes, or 0 (nothing written) if buf is null or cap is
// smaller than kBytes.
inline std::size_t encode(const Values& v, unsigned char* buf, std::size_t cap) noexcept {
    if (buf == nullptr || cap < kBytes) return 0;
    unsigned char* b = buf;
    detail::put_u32(b, kMagic);
    detail::put_u16(b, kVersion);
    detail::put_u16(b, static_cast<std::uint16_t>(kBytes));
#define AOFC_FRAME_PUT(name, type, doc) detail::put_##type(b, v.name);
    AOFC_FRAME(AOFC_FRAME_PUT)
#undef AOFC_FRAME_PUT
    detail::put_u32(b, crc32(buf, kBytes - 4));
    return kBytes;
}

// The frame of c's last step with sequence counter seq; returns the bytes written (kBytes) or 0.
template <class T>
std::size_t write(const Controller<T>& c, std::uint32_t seq, unsigned char* buf, std::size_t cap) noexcept {
    return encode(values(c, seq), buf, cap);
}

}  // namespace frame
}  // namespace aofc
