#pragma once

namespace spacearm::cli {
/// spacearm-cli: exit status 0 on success, 2 on bad input, 1 on an internal failure.
int main(int argc, char** argv);
}
