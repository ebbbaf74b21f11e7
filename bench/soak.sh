#!/usr/bin/env bash
# The long soak (issue #10): an 11 v 11 lockstep match of agent processes with a log for
# 30 minutes of play (OMNI_SOAK_S overrides), watched from outside: the server's resident
# memory and open descriptors after the first second and at the end, log records written
# and read back, and datagrams sent by the agents against those the server took. The
# suite runs the same test for 20 s of play.
#   bench/soak.sh            (after ./dev.sh demo or a release build)
set -euo pipefail
cd "$(dirname "$0")/.."
OMNI_SOAK_S="${OMNI_SOAK_S:-1800}" exec build/release/bin/integration_tests --gtest_filter='Soak.*'
