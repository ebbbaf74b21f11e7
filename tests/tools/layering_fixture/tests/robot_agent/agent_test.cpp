#include "kinematics/lower.hpp"  // allowed
#include "server/match/match.hpp"  // against the layering on purpose: a firmware test using the match
