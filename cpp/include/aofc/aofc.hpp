// aofc: adaptive output-feedback flight control core. Include this one header.
#pragma once

#include "controller.hpp"
