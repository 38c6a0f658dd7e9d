// The generated NAME.cpp, compiled as is, and the controller's size: the test checks that
// NAME_STORAGE_BYTES is 16 (the magic word's slot) + sizeof, rounded to 16, here (x86-64).
#include AOFC_CPP

extern "C" unsigned long aofc_probe_controller_bytes(void) noexcept;
extern "C" unsigned long aofc_probe_controller_bytes(void) noexcept {
    return static_cast<unsigned long>(sizeof(aofc::Controller<AOFC_NAME::Traits>));
}
