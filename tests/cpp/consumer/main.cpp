// Built against the installed package: an uninitialised controller refuses the sample.
#include <aofc/aofc.hpp>

int main() {
    static aofc::Controller<aofc::Traits<3, 0, 1, 5, 5>> c;
    aofc::Traits<3, 0, 1, 5, 5>::VecNYB ybar;
    ybar.setZero();
    const double u = c.step(0.1, 0.0, ybar);
    return (u == 0.0 && c.telemetry().status == aofc::kNotInitialised) ? 0 : 1;
}
