// `omniteam`: the command-line front end (tools/front_end.cpp).
#include "tools/front_end.hpp"

int main(int argc, char** argv) { return omni::tools::omniteam_main(argc, argv); }
