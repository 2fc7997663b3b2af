// A program built like a consumer of a package compiled for an ISA this CPU may lack: it links
// plugin/src/cpu_check.cpp with a required-feature list that includes AVX-512F and VP2INTERSECT
// (tests/CMakeLists.txt), and prints a line if it gets to main(). Run by tests/cpu_check_test.sh.
#include <cstdio>

int main() {
  std::puts("cpu_check_probe: reached main");
  return 0;
}
