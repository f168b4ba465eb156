#include "cli.hpp"

int main(int argc, char** argv) { return spacearm::cli::main(argc, argv); }
