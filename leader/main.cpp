// leader: the piconet master.
#include <cstdio>
int main() {
  std::fputs("leader: not built yet\n", stderr);
  return 2;
}
