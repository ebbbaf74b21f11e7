#pragma once
#include "field/upper.hpp"  // against the layering on purpose
