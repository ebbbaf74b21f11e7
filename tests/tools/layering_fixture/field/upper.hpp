#pragma once
#include "kinematics/lower.hpp"  // allowed
