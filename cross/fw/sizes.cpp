// sizeof the C++ controller behind NAME_t, for the firmware's report (as this compiler lays it out).
#include <cstdint>

#include <aofc/aofc.hpp>

#include CROSS_HPP

extern "C" const std::uint32_t cross_sizeof_controller;
extern "C" const std::uint32_t cross_sizeof_controller = sizeof(aofc::Controller<CROSS_NAME::Traits>);
