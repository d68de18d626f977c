// probe-train: trains the ANFIS tables (DESIGN.md §6, §8). See app.hpp.
#include "probe_train/app.hpp"

int main(int argc, char** argv) { return probe_train::run(argc, argv); }
